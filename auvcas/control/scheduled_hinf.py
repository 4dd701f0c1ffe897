"""The gain-scheduled H-infinity controller: ``K(U(t))`` read from a runtime gain table.

:class:`ScheduledHinf` is the paper's inner loop (:class:`auvcas.control.hinf.HinfController`,
Eqs. 9-10) with the gain evaluated at the measured surge speed, ``K(U)`` interpolated
piecewise-linearly per entry and clamped at the ends of the table (the interpolation of
:mod:`auvcas.design.schedule`).  The table is data: the grid and the gains are entries of the
parameter vector ``p`` of a fixed capacity (:data:`CAPACITIES`, padded), so one compiled
library per capacity (law ``hinf_sched_<capacity>``) serves every schedule, vehicle and
speed profile.  The law is the fixed-gain law's expression (same operations, in the same
order, as :func:`auvcas.control.hinf.hinf_law`) with ``K(U)`` in place of ``K``, and the
interpolation is a sum of hat functions, exact at the grid points; a one-point table gives
``K`` exactly, so it reproduces ``HinfController(K)`` bit for bit (tested on rk4 and c).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from auvcas.control.base import (
    ControlContext,
    context_symbols,
    controller_layout,
    hinf_command,
    law_function,
    law_symbols,
)
from auvcas.core.layout import Layout

__all__ = ["CAPACITIES", "ScheduledHinf", "scheduled_law", "table_layout"]

#: Table capacities; a schedule uses the smallest that holds its grid.
CAPACITIES: tuple[int, ...] = (4, 16, 32, 64)


@functools.cache
def table_layout(capacity: int) -> Layout:
    """``p`` of a capacity: the context, the padded ``grid`` [m/s], ``K`` rows, ``surge_max``."""
    return controller_layout(
        f"hinf_sched_{capacity}", [("grid", capacity), ("K", (capacity, 3)), ("surge_max", 1)]
    )


@dataclass(frozen=True)
class ScheduledHinf:
    """H-infinity state feedback with the gain scheduled on the surge speed.

    ``delta = sat(K(U) e - B+ f(x))`` as :class:`auvcas.control.hinf.HinfController`, with
    ``K(U)`` from the table, clamped to ``[grid[0], grid[-1]]``.

    Parameters
    ----------
    schedule : GainSchedule or object with ``grid`` (n,) [m/s] and ``K`` (n, 3)
        The table; n <= max(:data:`CAPACITIES`).
    """

    schedule: Any
    name: str = field(default="hinf-scheduled", init=False)
    grid: np.ndarray = field(init=False, repr=False)
    table: np.ndarray = field(init=False, repr=False)
    capacity: int = field(init=False)

    def __post_init__(self) -> None:
        g = np.asarray(getattr(self.schedule, "grid", None), dtype=float).reshape(-1)
        K = np.asarray(getattr(self.schedule, "K", None), dtype=float)
        if g.size < 1 or K.shape != (g.size, 3):
            raise ValueError(f"schedule needs grid (n,) and K (n, 3), got {g.shape}, {K.shape}")
        if not (np.all(np.isfinite(g)) and np.all(np.isfinite(K)) and np.all(g > 0)):
            raise ValueError("schedule grid and K must be finite, grid > 0 m/s")
        if np.any(np.diff(g) <= 0):
            raise ValueError("schedule grid must be strictly increasing")
        cap = next((c for c in CAPACITIES if c >= g.size), None)
        if cap is None:
            raise ValueError(
                f"schedule has {g.size} points; the largest table holds {CAPACITIES[-1]}"
            )
        for a in (g, K):
            a.setflags(write=False)
        object.__setattr__(self, "grid", g)
        object.__setattr__(self, "table", K)
        object.__setattr__(self, "capacity", cap)

    def n_states(self) -> int:
        """No internal state (static feedback)."""
        return 0

    def initial_state(self, x0: np.ndarray, ctx: ControlContext) -> np.ndarray:
        """Empty controller state, shape (0,)."""
        return np.zeros(0)

    def layout(self) -> Layout:
        """:func:`table_layout` of the capacity."""
        return table_layout(self.capacity)

    def parameters(self, ctx: ControlContext) -> np.ndarray:
        """``p``: context, grid padded by ``grid[-1] + 1, + 2, ...``, K padded by its last row."""
        n, cap = self.grid.size, self.capacity
        pad = self.grid[-1] + np.arange(1, cap - n + 1, dtype=float)
        grid = np.concatenate([self.grid, pad])
        K = np.vstack([self.table, np.repeat(self.table[-1:], cap - n, axis=0)])
        return self.layout().pack(ctx=ctx.context(), grid=grid, K=K, surge_max=float(self.grid[-1]))

    def law(self) -> ca.Function:
        """``law(t, x[4], xc[0], z_ref, U, p) -> (delta, xc_dot[0], theta_d)``."""
        return scheduled_law(self.capacity)


def _hat_weights(grid: Any, U: Any, capacity: int) -> list[Any]:
    """Hat-function weights ``h_i(U)`` of linear interpolation (``sum h_i = 1``, exact at nodes)."""
    h = []
    for i in range(capacity):
        parts = []
        if i > 0:
            parts.append((U - grid[i - 1]) / (grid[i] - grid[i - 1]))
        if i < capacity - 1:
            parts.append((grid[i + 1] - U) / (grid[i + 1] - grid[i]))
        w = parts[0] if len(parts) == 1 else ca.fmin(parts[0], parts[1])
        h.append(ca.fmax(0, w))
    return h


@functools.cache
def scheduled_law(capacity: int) -> ca.Function:
    """The law of :class:`ScheduledHinf` for a table capacity (built once per capacity)."""
    lay = table_layout(capacity)
    s = law_symbols(lay.size)
    pu = lay.unpack(s.p)
    Uc = ca.fmin(ca.fmax(s.U, pu.grid[0]), pu.surge_max)  # clamped at the ends of the table
    h = _hat_weights(pu.grid, Uc, capacity)
    K = h[0] * pu.K[0, :]
    for i in range(1, capacity):
        K = K + h[i] * pu.K[i, :]
    delta, theta_d = hinf_command(s.x, s.z_ref, s.U, context_symbols(pu.ctx, s.U), K)
    return law_function(f"hinf_sched_{capacity}", s, delta, ca.SX(0, 1), theta_d)
