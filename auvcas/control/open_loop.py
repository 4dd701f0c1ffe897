"""Open-loop stern-plane profiles: a "controller" that plays back ``delta(t)`` for model checks.

:class:`OpenLoop` holds the stern angle piecewise constant from each knot of a profile
``t:delta,...`` (e.g. a tank test's commanded fin steps) and implements
:class:`auvcas.control.base.Controller`, so every backend (CVODES, RK4, generated C) can
replay it against the model.  A CasADi law cannot hold a variable-length table as a
shape-free graph, so the layout has room for :data:`MAX_KNOTS` knots, padded, and the law
selects the current one with ``if_else`` on ``t``; the law's name carries the capacity.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from auvcas.control.base import (
    ControlContext,
    controller_layout,
    law_function,
    law_symbols,
    saturate,
)
from auvcas.core.layout import Layout
from auvcas.core.units import parse_angle
from auvcas.model.speed import parse_knot_pairs

__all__ = ["MAX_KNOTS", "OpenLoop", "open_loop_law", "parse_stern_profile"]

#: Knot capacity of the open-loop law (the law's name says it: ``open_loop_law_32``).
MAX_KNOTS = 32


@functools.cache
def _layout(capacity: int) -> Layout:
    return controller_layout(f"open_loop_{capacity}", [("times", capacity), ("deltas", capacity)])


@dataclass(frozen=True)
class OpenLoop:
    """Play back a stern-angle profile: ``delta(t) = delta_i`` for ``t_i <= t < t_(i+1)``.

    Before the first knot the first angle holds; after the last, the last.  The command is
    saturated at the stern limit of the run (:func:`auvcas.control.base.saturate`), as
    the real fin would be.  There is no feedback: ``theta_d`` is reported as 0.

    Parameters
    ----------
    knots : sequence of (t [s], delta [rad])
        1 to :data:`MAX_KNOTS` knots, finite, times strictly increasing.

    Examples
    --------
    >>> OpenLoop(parse_stern_profile("0:0,1:0.0873")).knots
    ((0.0, 0.0), (1.0, 0.0873))
    """

    knots: tuple[tuple[float, float], ...]
    name: str = field(default="open-loop", init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "knots", _check_knots(self.knots))

    def n_states(self) -> int:
        """No controller state."""
        return 0

    def initial_state(self, x0: np.ndarray, ctx: ControlContext) -> np.ndarray:
        """Empty state, shape (0,)."""
        return np.zeros(0)

    def layout(self) -> Layout:
        """Context, then ``times`` and ``deltas`` padded to :data:`MAX_KNOTS`."""
        return _layout(MAX_KNOTS)

    def parameters(self, ctx: ControlContext) -> np.ndarray:
        """``p``: padded knots (extra times after the last, repeating its angle)."""
        t = [k[0] for k in self.knots]
        d = [k[1] for k in self.knots]
        pad = MAX_KNOTS - len(t)
        # padding knots repeat the last angle, so they never change delta(t)
        t += [t[-1] + 1.0 + i for i in range(pad)]
        d += [d[-1]] * pad
        return self.layout().pack(ctx=ctx.context(), times=t, deltas=d)

    def breakpoints(self) -> tuple[float, ...]:
        """Times [s] where ``delta`` jumps (an adaptive integrator should restart there)."""
        return tuple(
            t
            for (t, d), (_, d_prev) in zip(self.knots[1:], self.knots[:-1], strict=True)
            if d != d_prev
        )

    def law(self) -> ca.Function:
        """``law(t, x, xc[0], z_ref, U, p) -> (delta, xc_dot[0], theta_d = 0)``."""
        return open_loop_law(MAX_KNOTS)


@functools.cache
def open_loop_law(capacity: int = MAX_KNOTS) -> ca.Function:
    """The piecewise-constant playback law with room for ``capacity`` knots (built once)."""
    lay = _layout(capacity)
    s = law_symbols(lay.size)
    pu = lay.unpack(s.p)
    delta = pu.deltas[0]
    for i in range(1, capacity):
        delta = ca.if_else(s.t >= pu.times[i], pu.deltas[i], delta)
    stern = saturate(delta, pu.ctx.stern_limit)
    return law_function(f"open_loop_law_{capacity}", s, stern, ca.SX(0, 1), ca.SX(0))


def _check_knots(knots: object) -> tuple[tuple[float, float], ...]:
    if isinstance(knots, str):
        raise ValueError("stern profile knots must be (t, delta) pairs; parse text first")
    try:
        items = list(knots)  # type: ignore[call-overload]
    except TypeError:
        raise ValueError("stern profile knots must be a sequence of (t, delta) pairs") from None
    if not 1 <= len(items) <= MAX_KNOTS:
        raise ValueError(f"stern profile needs 1 to {MAX_KNOTS} knots, got {len(items)}")
    out: list[tuple[float, float]] = []
    for i, k in enumerate(items):
        try:
            t, d = (float(v) for v in k)
        except (TypeError, ValueError, OverflowError):
            raise ValueError(
                f"stern knot {i} must be two numbers (t, delta), got {_short(k)}"
            ) from None
        if not (math.isfinite(t) and math.isfinite(d)):
            raise ValueError(f"stern knot {i} must be finite, got ({t!r}, {d!r})")
        if out and not t > out[-1][0]:
            raise ValueError(
                f"stern knot {i}: times must be strictly increasing, got t = {t:g} s "
                f"after {out[-1][0]:g} s"
            )
        out.append((t, d))
    return tuple(out)


def _short(value: object, n: int = 60) -> str:
    text = " ".join(repr(value).split())
    return text if len(text) <= n else text[: n - 3] + "..."


def parse_stern_profile(text: str) -> tuple[tuple[float, float], ...]:
    """Parse ``"t:delta,t:delta,..."`` (seconds, radians), e.g. ``"0:0,1:0.0873"``.

    A knot may carry units: ``"0:5deg,100:-5deg"`` (:mod:`auvcas.core.units`).

    Raises
    ------
    ValueError
        One line naming the bad knot.

    Examples
    --------
    >>> parse_stern_profile("0:0, 10:-0.05")
    ((0.0, 0.0), (10.0, -0.05))
    """
    if not isinstance(text, str) or not text.strip():
        raise ValueError("stern profile must be 't:delta,t:delta,...' (s, rad), e.g. 0:0,1:0.0873")
    return _check_knots(parse_knot_pairs(text.split(","), "stern", "delta", parse_angle))
