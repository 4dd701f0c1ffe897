"""Checks of values read from TOML files (vehicle and mission files): one-line errors."""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path
from typing import Any

from auvcas.core._io import MAX_NESTING, read_input_text

__all__ = ["MAX_TOML_BYTES", "kind", "number", "one_line", "parse", "read_text", "short"]

#: Largest vehicle or mission file read [bytes] (a full vehicle file is ~3 kB).
MAX_TOML_BYTES = 1 << 20

_SEGMENT = r"""(?:[A-Za-z0-9_-]+|"[^"\n]*"|'[^'\n]*')"""
#: A dotted key of more than MAX_NESTING parts (tomllib needs quadratic time for them).
_DEEP_KEY = re.compile(
    rf"(?:^|[{{,\[])[ \t]*{_SEGMENT}(?:[ \t]*\.[ \t]*{_SEGMENT}){{{MAX_NESTING},}}", re.M
)


def one_line(exc: BaseException) -> str:
    """The message of ``exc`` on one line."""
    return " ".join(str(exc).split())


def parse(text: Any, filename: str) -> dict[str, Any]:
    """The TOML document of ``text``; a one-line ``ValueError`` naming ``filename``."""
    if not isinstance(text, str):
        raise ValueError(f"{filename}: expected TOML text, got {kind(text)}")
    if len(text) > MAX_TOML_BYTES:
        raise ValueError(f"{filename}: {len(text)} characters, over {MAX_TOML_BYTES}")
    if _DEEP_KEY.search(text):
        raise ValueError(f"{filename}: a dotted key of more than {MAX_NESTING} parts")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{filename}: TOML syntax error: {one_line(exc)}") from None
    except RecursionError:
        raise ValueError(f"{filename}: TOML syntax error: nested too deeply") from None


def read_text(path: str | Path, what: str) -> str:
    """The UTF-8 text of file ``path`` (a ``what`` file); one-line ``ValueError`` naming it.

    Only a regular file of at most :data:`MAX_TOML_BYTES` is read
    (:func:`auvcas.core._io.read_input`): a link to ``/dev/zero`` is refused at once.
    """
    return read_input_text(path, what, MAX_TOML_BYTES)


def kind(value: Any) -> str:
    """How a TOML value reads in an error message (``"a string"``, ``"an array"``...)."""
    return {
        bool: "a boolean",
        str: "a string",
        list: "an array",
        dict: "a table",
    }.get(type(value), type(value).__name__)


def short(value: Any, n: int = 60) -> str:
    """``repr(value)`` cut to ``n`` characters."""
    text = repr(value)
    return text if len(text) <= n else text[: n - 3] + "..."


def number(where: str, value: Any) -> float:
    """``value`` as a finite float, else a one-line ``ValueError`` naming ``where``.

    Examples
    --------
    >>> number("vehicle.mass", 30)
    30.0
    """
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{where} must be a number, got {kind(value)} {short(value)}")
    try:
        out = float(value)
    except OverflowError:
        raise ValueError(f"{where} is too large for a float, got {short(value)}") from None
    if not math.isfinite(out):
        raise ValueError(f"{where} must be finite, got {out!r}")
    return out
