"""Surge-speed profiles ``U(t)``: piecewise-linear knots, constant outside them.

The surge speed is not a state of the diving-plane model: it is prescribed (measured on
the vehicle) and enters the plant, the guidance's ``atan(w / U)`` and the controller's
cancellation terms at every instant.  :class:`SpeedProfile` is the one description of it
used by every backend; :meth:`SpeedProfile.constant` is the paper's case.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvcas.core.units import parse_speed, parse_time

__all__ = ["SpeedProfile", "parse_knot_pairs", "parse_speed_profile"]


@dataclass(frozen=True)
class SpeedProfile:
    """Surge speed ``U(t)`` [m/s] through knots ``(t_i, U_i)``.

    Piecewise-linear between knots, equal to ``U_0`` before the first knot and to the last
    speed after the last knot.

    Parameters
    ----------
    knots : sequence of (t [s], U [m/s])
        At least one knot; times finite and strictly increasing; speeds finite and > 0.

    Raises
    ------
    ValueError
        Naming the first bad knot.

    Examples
    --------
    >>> p = SpeedProfile(((0.0, 1.5), (300.0, 2.5)))
    >>> p.at(150.0), p.at(-1.0), p.at(1e6)
    (2.0, 1.5, 2.5)
    >>> SpeedProfile.constant(2.0).is_constant
    True
    """

    knots: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        if isinstance(self.knots, str):
            raise ValueError("SpeedProfile.knots must be a sequence of (t, U) pairs")
        try:
            knots = [tuple(k) for k in self.knots]
        except TypeError:
            raise ValueError("SpeedProfile.knots must be a sequence of (t, U) pairs") from None
        if not knots:
            raise ValueError("SpeedProfile needs at least one knot (t, U)")
        out = []
        for i, k in enumerate(knots):
            if len(k) != 2:
                raise ValueError(f"speed knot {i} must be a pair (t, U), got {k!r}")
            try:
                t, U = float(k[0]), float(k[1])
            except (TypeError, ValueError):
                raise ValueError(f"speed knot {i} must be numbers (t, U), got {k!r}") from None
            if not math.isfinite(t):
                raise ValueError(f"speed knot {i}: time must be finite, got {k[0]!r}")
            if not (math.isfinite(U) and U > 0):
                raise ValueError(f"speed knot {i} (t = {t:g} s): U must be finite and > 0 m/s, "
                                 f"got {k[1]!r}")  # fmt: skip
            if out and not t > out[-1][0]:
                raise ValueError(
                    f"speed knot {i}: times must be strictly increasing, got t = {t:g} s "
                    f"after {out[-1][0]:g} s"
                )
            out.append((t, U))
        object.__setattr__(self, "knots", tuple(out))

    @classmethod
    def constant(cls, surge: float) -> SpeedProfile:
        """A constant speed ``surge`` [m/s] (one knot at t = 0)."""
        return cls(((0.0, surge),))

    @property
    def times(self) -> np.ndarray:
        """Knot times [s]."""
        return np.array([k[0] for k in self.knots])

    @property
    def speeds(self) -> np.ndarray:
        """Knot speeds [m/s]."""
        return np.array([k[1] for k in self.knots])

    @property
    def is_constant(self) -> bool:
        """True if every knot has the same speed."""
        return len({k[1] for k in self.knots}) == 1

    @property
    def range(self) -> tuple[float, float]:
        """Lowest and highest speed [m/s]."""
        s = self.speeds
        return float(s.min()), float(s.max())

    def at(self, t: Any) -> Any:
        """``U(t)`` [m/s]; a float for scalar ``t``, else an array of ``t``'s shape."""
        ta = np.asarray(t, dtype=float)
        if len(self.knots) == 1:
            out = np.full(ta.shape, self.knots[0][1])
        else:
            out = np.interp(ta, self.times, self.speeds)
        return float(out) if out.ndim == 0 else out

    def segments(self, start: float, end: float) -> list[tuple[float, float, float, float]]:
        """Linear pieces ``(a, b, U(a), dU/dt)`` covering ``[start, end]`` [s, s, m/s, m/s^2].

        Breaks fall on the knots inside ``(start, end)``; within a piece
        ``U(t) = U(a) + dU/dt (t - a)`` exactly.
        """
        inner = [t for t, _ in self.knots if start < t < end]
        edges = [start, *inner, end]
        out = []
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            ua, ub = self.at(a), self.at(b)
            out.append((a, b, ua, (ub - ua) / (b - a) if b > a else 0.0))
        return out

    def to_text(self) -> str:
        """The CLI form ``t:U,t:U,...``."""
        return ",".join(f"{t:g}:{U:g}" for t, U in self.knots)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready ``{"knots": [[t, U], ...], "interpolation": ...}``."""
        return {
            "knots": [list(k) for k in self.knots],
            "interpolation": "piecewise-linear, constant outside the knots",
        }


def parse_speed_profile(text: str) -> SpeedProfile:
    """Parse the CLI form ``"t:U,t:U,..."`` (e.g. ``"0:1.5,300:2.5"``) or a single ``"U"``.

    Raises
    ------
    ValueError
        One line naming the bad knot.

    Examples
    --------
    >>> parse_speed_profile("0:1.5,300:2.5").knots
    ((0.0, 1.5), (300.0, 2.5))
    """
    if not isinstance(text, str) or not text.strip():
        raise ValueError("speed profile must be 't:U,t:U,...' (e.g. 0:1.5,300:2.5)")
    parts = [p.strip() for p in text.split(",")]
    if len(parts) == 1 and ":" not in parts[0]:
        try:
            return SpeedProfile.constant(parse_speed(parts[0]))
        except ValueError:
            raise ValueError(f"speed profile: bad speed {parts[0]!r}") from None
    return SpeedProfile(tuple(parse_knot_pairs(parts, "speed", "U", parse_speed)))


def parse_knot_pairs(
    parts: list[str], name: str, value: str, parse_value: Callable[[str], float] = float
) -> list[tuple[float, float]]:
    """The ``(t, value)`` numbers of knot strings ``"t:value"`` (the CLI profile forms).

    ``t`` is a time (bare seconds or with a unit, ``2min``, :func:`auvcas.core.units.parse_time`);
    ``value`` is read by ``parse_value`` (e.g. :func:`~auvcas.core.units.parse_angle` for
    ``5deg``).

    Raises
    ------
    ValueError
        One line naming the bad knot: ``"{name} knot {i}: expected 't:{value}', ..."``.

    Examples
    --------
    >>> parse_knot_pairs(["0:1.5", " 300:2.5"], "speed", "U")
    [(0.0, 1.5), (300.0, 2.5)]
    """
    knots = []
    for i, raw in enumerate(parts):
        part = raw.strip()
        fields = part.split(":")
        if len(fields) != 2:
            raise ValueError(f"{name} knot {i}: expected 't:{value}', got {part!r}")
        if any(f.strip().lower().lstrip("+-") in ("nan", "inf", "infinity") for f in fields):
            raise ValueError(f"{name} knot {i} must be finite, got {part!r}")
        try:
            knots.append((parse_time(fields[0]), parse_value(fields[1])))
        except ValueError:
            raise ValueError(
                f"{name} knot {i}: expected numbers 't:{value}', got {part!r}"
            ) from None
    return knots
