"""Checks of values read from TOML files (vehicle and mission files): one-line errors."""

from __future__ import annotations

import math
from typing import Any

__all__ = ["kind", "number", "short"]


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
