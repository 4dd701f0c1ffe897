"""Quantities with units where people write them: ``3kn``, ``13.6 deg``, ``2 min``.

One parser for the command line and the files.  A bare number is SI (m/s, rad, s); a
number followed by a unit of the expected dimension is converted to SI; any other unit is
a one-line ``ValueError`` listing the accepted ones.  Knots are international knots,
1 kn = 1852 m / 3600 s exactly.
"""

from __future__ import annotations

import math
import re
from typing import Literal

__all__ = [
    "ANGLE_UNITS",
    "SPEED_UNITS",
    "TIME_UNITS",
    "Dimension",
    "parse_angle",
    "parse_quantity",
    "parse_speed",
    "parse_time",
]

Dimension = Literal["speed", "angle", "time"]

#: Speed units and their value in m/s.
SPEED_UNITS: dict[str, float] = {
    "m/s": 1.0,
    "kn": 1852.0 / 3600.0,
    "kt": 1852.0 / 3600.0,
    "knot": 1852.0 / 3600.0,
    "knots": 1852.0 / 3600.0,
    "km/h": 1.0 / 3.6,
}
#: Angle units and their value in rad.
ANGLE_UNITS: dict[str, float] = {
    "rad": 1.0,
    "deg": math.pi / 180.0,
    "°": math.pi / 180.0,
}
#: Time units and their value in s.
TIME_UNITS: dict[str, float] = {"s": 1.0, "min": 60.0, "h": 3600.0}

_UNITS: dict[str, dict[str, float]] = {
    "speed": SPEED_UNITS,
    "angle": ANGLE_UNITS,
    "time": TIME_UNITS,
}
_SI = {"speed": "m/s", "angle": "rad", "time": "s"}
_A = {"speed": "a speed", "angle": "an angle", "time": "a time"}
_NUMBER = re.compile(r"\s*([+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)\s*(.*?)\s*")


def parse_quantity(text: str | float | int, dimension: Dimension) -> float:
    """The SI value of ``text``: a bare number (already SI) or ``<number> <unit>``.

    Parameters
    ----------
    text : str or number
        E.g. ``"1.5"``, ``"3kn"``, ``"13.6 deg"``, ``"-5deg"``; a number is returned as a
        float.
    dimension : {"speed", "angle", "time"}
        What ``text`` measures (SI: m/s, rad, s).

    Returns
    -------
    float
        Finite value in SI units.

    Raises
    ------
    ValueError
        One line naming ``text``: not a number, an unknown unit (listing the accepted ones),
        or a non-finite value.

    Examples
    --------
    >>> round(parse_quantity("3kn", "speed"), 6)
    1.543333
    >>> round(parse_quantity("13.6 deg", "angle"), 6)
    0.237365
    >>> parse_quantity("2", "time")
    2.0
    """
    if dimension not in _UNITS:
        raise ValueError(f"unknown dimension {dimension!r}; expected one of {list(_UNITS)}")
    units = _UNITS[dimension]
    if isinstance(text, bool):
        raise ValueError(f"expected {_A[dimension]}, got {text!r}")
    if isinstance(text, int | float):
        value = float(text)
    else:
        if not isinstance(text, str):
            raise ValueError(f"expected {_A[dimension]}, got {text!r}")
        m = _NUMBER.fullmatch(text)
        if m is None:
            raise ValueError(
                f"expected {_A[dimension]} as a number [{_SI[dimension]}] or a number with a "
                f"unit ({', '.join(units)}), got {text!r}"
            )
        unit = m.group(2)
        if unit and unit not in units:
            raise ValueError(
                f"unknown {dimension} unit {unit!r} in {text!r}; use one of {', '.join(units)} "
                f"(a bare number is {_SI[dimension]})"
            )
        value = float(m.group(1)) * (units[unit] if unit else 1.0)
    if not math.isfinite(value):
        raise ValueError(f"expected a finite value for {_A[dimension]}, got {text!r}")
    return value


def parse_speed(text: str | float | int) -> float:
    """A speed in m/s (``"1.5"``, ``"3kn"``, ``"5.4 km/h"``); see :func:`parse_quantity`."""
    return parse_quantity(text, "speed")


def parse_angle(text: str | float | int) -> float:
    """An angle in rad (``"0.1"``, ``"5deg"``, ``"-5 deg"``); see :func:`parse_quantity`."""
    return parse_quantity(text, "angle")


def parse_time(text: str | float | int) -> float:
    """A time in s (``"100"``, ``"2 min"``); see :func:`parse_quantity`."""
    return parse_quantity(text, "time")
