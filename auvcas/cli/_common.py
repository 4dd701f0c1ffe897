"""Shared pieces of the command-line front: argument types, error mapping, output."""

from __future__ import annotations

import argparse
import importlib
import re
import sys
from collections.abc import Callable
from typing import Any

from auvcas.core import _io
from auvcas.core._validate import finite_float, finite_vector, positive_float
from auvcas.core.names import SCENARIO_NAMES
from auvcas.core.units import parse_speed
from auvcas.model.speed import parse_speed_profile


class ArgumentParser(argparse.ArgumentParser):
    """An ``argparse.ArgumentParser`` whose errors are one line on stderr and exit 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        m = re.fullmatch(r"argument (--[\w-]+)(?:/[^:]*)?: expected one argument", message)
        if m:  # argparse reads a value starting with '-' (e.g. -0.068,0,0) as an option
            message += f" (a value starting with '-' is written {m.group(1)}=VALUE)"
        self.exit(2, f"{self.prog}: error: {message}\n")


def whole_number(minimum: int, maximum: int | None = None) -> Callable[[str], int]:
    """argparse type factory: a whole number in ``[minimum, maximum]`` (a one-line error
    otherwise).  At most 20 characters are parsed, so a huge number costs nothing.

    Examples
    --------
    >>> whole_number(2)("3")
    3
    """
    bound = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"

    def parse(text: str) -> int:
        n = None
        if len(text) <= 20:
            try:
                n = int(text)
            except ValueError:
                n = None
        if n is None or n < minimum or (maximum is not None and n > maximum):
            raise argparse.ArgumentTypeError(
                f"expected a whole number {bound}, got {text[:40]!r}"
            ) from None
        return n

    return parse


def positive(text: str) -> float:
    """argparse type: a finite number > 0."""
    try:
        return positive_float("value", text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc).replace("value ", "", 1)) from None


def bounded(lo: float, hi: float, unit: str) -> Callable[[str], float]:
    """argparse type factory: a finite number in ``[lo, hi]`` (``unit`` for the message).

    Examples
    --------
    >>> bounded(0.1, 1000.0, "Hz")("10")
    10.0
    """

    def parse(text: str) -> float:
        try:
            v = finite_float("value", text[:40])
        except ValueError:
            v = None
        if v is None or not lo <= v <= hi:
            raise argparse.ArgumentTypeError(
                f"expected a number in [{lo:g}, {hi:g}] {unit}, got {text[:40]!r}"
            )
        return v

    return parse


def finite(text: str) -> float:
    """argparse type: a finite number."""
    try:
        return finite_float("value", text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc).replace("value ", "", 1)) from None


def vector3(text: str) -> tuple[float, float, float]:
    """argparse type: three finite comma-separated numbers, e.g. ``0,0,0.1``."""
    parts = [p.strip() for p in text.split(",")]
    try:
        vals = [float(p) for p in parts]
        arr = finite_vector("value", vals, 3)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected three finite comma-separated numbers, got {text!r}"
        ) from None
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def _speed(text: str) -> float:
    value = parse_speed(text)
    if not value > 0:
        raise ValueError(f"a speed must be > 0, got {text!r}")
    return value


def speed(text: str) -> float:
    """argparse type: a surge speed > 0, bare in m/s or with a unit (``3kn``, ``5 km/h``)."""
    try:
        return _speed(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def speed_list(text: str) -> tuple[float, ...]:
    """argparse type: comma-separated surge speeds ``U[,U...]`` > 0 (m/s, or ``3kn`` etc.)."""
    parts = [p.strip() for p in text.split(",")]
    try:
        return tuple(_speed(p) for p in parts)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated speeds > 0 [m/s or with a unit, e.g. 3kn], got "
            f"{text!r} ({exc})"
        ) from None


def speed_range(text: str) -> tuple[float, float, int]:
    """argparse type: ``A:B[:N]``, N speeds from A to B [m/s] (0 < A <= B, N >= 1, default 6)."""
    parts = [p.strip() for p in text.split(":")]
    bad = argparse.ArgumentTypeError(
        f"expected A:B[:N] with speeds 0 < A <= B [m/s] and a whole N >= 1, got {text!r}"
    )
    if len(parts) not in (2, 3):
        raise bad
    try:
        lo, hi = _speed(parts[0]), _speed(parts[1])
        n = int(parts[2]) if len(parts) == 3 else 6
    except ValueError:
        raise bad from None
    if hi < lo or n < 1 or (n == 1 and hi != lo):
        raise bad
    return lo, hi, n


def speed_profile(text: str):
    """argparse type: a surge-speed profile ``t:U,t:U,...`` [s:m/s] (or one speed ``U``)."""

    try:
        return parse_speed_profile(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def finite_pair_list(parse):
    """argparse type from a parser that raises ``ValueError`` with one line.

    ``parse`` is a callable, or ``"module:function"`` imported only when an argument is
    converted (so that building the parser loads no heavy dependency).
    """

    def _type(text: str):
        fn = parse
        if isinstance(fn, str):
            module, _, attr = fn.partition(":")
            fn = getattr(importlib.import_module(module), attr)
        try:
            return fn(text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(" ".join(str(exc).split())) from None

    name = parse.partition(":")[2] if isinstance(parse, str) else parse.__name__
    _type.__name__ = name or "value"
    return _type


def print_json(obj: Any) -> None:
    """Print one strict JSON object on stdout."""
    sys.stdout.write(_io.dumps(obj) + "\n")


def format_matrix(name: str, M: Any, fmt: str = "{:10.4f}") -> str:
    """Human-readable matrix block: ``name =`` then one indented row per line."""
    import numpy as np

    M = np.atleast_2d(np.asarray(M, dtype=float))
    rows = ["  [" + " ".join(fmt.format(v) for v in row) + " ]" for row in M]
    return f"{name} =\n" + "\n".join(rows)


def add_scenario_argument(
    p: argparse.ArgumentParser, *, default: str | None = None, required: bool = False,
    unless: str | None = None,
) -> None:  # fmt: skip
    """``--scenario``, declared the same way by every subcommand.

    The choices are :data:`auvcas.core.names.SCENARIO_NAMES`; the help text names each
    case and states the default rule: ``default`` (a case), ``required``, or
    ``unless`` (required unless that other option is given, checked by the caller).
    """
    if unless is not None:
        rule = f"required unless {unless}"
    elif required:
        rule = "required"
    else:
        rule = f"default {default}"
    p.add_argument(
        "--scenario",
        choices=SCENARIO_NAMES,
        default=default,
        required=required,
        help="paper case: nominal, perturbed (D_i omega(t)) or uncertain (+ M Delta(t) N x); "
        + rule,
    )


#: The flag of each LMI option (:class:`auvcas.design.options.LMIOptions` field), for errors.
LMI_FLAGS = {
    "max_gain": "--max-gain",
    "decay_rate": "--decay-rate",
    "effort_weight": "--effort-weight",
    "alpha_slack": "--alpha-slack",
    "alpha": "--feasibility-alpha",
    "solver": "--solver",
}


def number(text: str) -> float:
    """argparse type of the LMI options: any float, nan and inf included.

    Their ranges are checked by :class:`~auvcas.design.options.LMIOptions` (see
    :func:`lmi_options`), which names the range in its one-line error.
    """
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None


def lmi_options(case: str, changes: dict[str, Any]):
    """``LMIOptions.for_scenario(case, **changes)``; a bad value is a ValueError naming its flag."""
    from auvcas.design.options import LMIOptionError, LMIOptions

    try:
        return LMIOptions.for_scenario(case, **changes)
    except LMIOptionError as exc:
        flag = LMI_FLAGS.get(exc.field)
        raise ValueError(f"{flag}: {exc}" if flag else str(exc)) from None
