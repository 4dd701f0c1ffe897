"""The plant between control samples of the sampled-data loop, on the three backends.

Within one control period the command ``u`` is held (ZOH) and the plant -- the model
with the scenario's disturbance and uncertainty, optionally the stern servo
(:mod:`auvcas.model.actuator`) -- is integrated over the period's ``dt`` grid:

* ``"rk4"``: classical RK4 steps of ``dt``, the CasADi Function ``plant_step``
  (:func:`plant_step_function`) folded by ``mapaccum`` over the period;
* ``"c"``: the same ``plant_step`` as generated C, the period's steps looped in C
  (:mod:`auvcas.codegen.period_lib`), one ctypes call per period: the same arithmetic as ``"rk4"``
  up to round-off and contraction (FMA);
* ``"cvodes"``: CasADi CVODES (:data:`~auvcas.sim.closed_loop.CVODES_OPTIONS`) with ``u`` a
  parameter, the signals and ``U(t)`` functions of time in the right-hand side as in the
  continuous ``"cvodes"`` backend, restarted at every sample, speed knot and fault time
  inside a period, and sampled on the ``dt`` grid.

:func:`rk4_periods`, :func:`c_periods` and :func:`cvodes_periods` return the integrator of
a run as a :class:`PlantPeriods`; the backend registry :mod:`auvcas.sim.backends` picks one
(and falls back from ``"c"`` to ``"rk4"``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import casadi as ca
import numpy as np

from auvcas.codegen import period_lib as c_sampled
from auvcas.core._memo import Memo
from auvcas.model.actuator import ACTUATOR_LAYOUT
from auvcas.sim.closed_loop import (
    CVODES_OPTIONS,
    DIVERGED_LIMIT,
    N_OSC,
    PLANT_LAYOUT,
    TRIG_PER_OSC,
    ClosedLoop,
    TimeGrid,
    actuated_plant_rhs,
    cvodes_solve,
    divergence_error,
    plant_rhs,
    stage_signals,
    stage_speeds,
    step_trig,
)

__all__ = [
    "PlantPeriods",
    "c_periods",
    "cvodes_periods",
    "plant_step_function",
    "rk4_periods",
]

_STEPS: Memo[ca.Function] = Memo("sampled-data plant steps", maxsize=4)
_MAPS: Memo[ca.Function] = Memo("sampled-data plant maps", maxsize=64)
_CVODES: Memo[ca.Function] = Memo("sampled-data CVODES integrators", maxsize=64)

#: Relative tolerance (in units of dt) below which a time counts as on a grid point.
_SNAP = 1e-6


def _n_pp(actuated: bool) -> int:
    return PLANT_LAYOUT.size + (ACTUATOR_LAYOUT.size if actuated else 0)


def _plant_rhs(t, Xp, u, U, pp, active, y=None):
    """Plant state derivative ``(xdot[4], [fin_dot])`` (symbolic; ``y``: signals at t)."""
    x = Xp[:4]
    if Xp.numel() == 5:
        xdot, fin_dot = actuated_plant_rhs(t, x, Xp[4], u, U, pp, active, y)
        return ca.vertcat(xdot, fin_dot)
    return plant_rhs(t, x, u, U, pp, y)


def _build_plant_step(actuated: bool) -> ca.Function:
    n_p = 4 + int(actuated)
    Xp = ca.SX.sym("Xp", n_p)
    t, dt, u = ca.SX.sym("t"), ca.SX.sym("dt"), ca.SX.sym("u")
    U3, pp = ca.SX.sym("U", 3), ca.SX.sym("pp", _n_pp(actuated))
    trig = ca.SX.sym("trig", TRIG_PER_OSC * N_OSC)
    act = 0
    if actuated:
        t_f = ACTUATOR_LAYOUT.unpack(pp[PLANT_LAYOUT.size :]).t_fault
        act = ca.if_else(t + dt / 2 >= t_f, 1, 0)  # as in the continuous actuated loop
    y0, y1, y2 = stage_signals(trig)
    k1 = _plant_rhs(t, Xp, u, U3[0], pp, act, y0)
    k2 = _plant_rhs(t + dt / 2, Xp + dt / 2 * k1, u, U3[1], pp, act, y1)
    k3 = _plant_rhs(t + dt / 2, Xp + dt / 2 * k2, u, U3[1], pp, act, y1)
    k4 = _plant_rhs(t + dt, Xp + dt * k3, u, U3[2], pp, act, y2)
    return ca.Function(
        "plant_step", [Xp, t, dt, u, U3, pp, trig], [Xp + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)],
        ["Xp", "t", "dt", "u", "U", "pp", "trig"], ["Xp_next"], {"cse": True},
    )  # fmt: skip


def plant_step_function(actuated: bool) -> ca.Function:
    """``plant_step(Xp, t, dt, u, U[3], pp, trig) -> Xp_next``: one RK4 step, ``u`` held.

    ``Xp = (w, q, theta, z)``, plus the fin angle [rad] when ``actuated``; ``U`` the surge
    speeds [m/s] at ``t, t + dt/2, t + dt``; ``pp`` :data:`~auvcas.sim.closed_loop.PLANT_LAYOUT`
    (then :data:`~auvcas.model.actuator.ACTUATOR_LAYOUT`); ``trig`` as ``cl_step``'s
    (:func:`~auvcas.sim.closed_loop.step_trig`).  The fault flag is ``t + dt/2 >= t_fault`` for
    all four stages, as in the continuous actuated loop.  Built once per variant.
    """
    return _STEPS.get(bool(actuated), lambda: _build_plant_step(bool(actuated)))


class PlantPeriods(Protocol):
    """The plant integrator of one sampled-data run."""

    #: Backend actually used ("rk4", "c" or "cvodes").
    backend: str

    def advance(self, X: np.ndarray, j0: int, j1: int, u: float) -> None:
        """Fill ``X[j0+1 : j1+1]`` from ``X[j0]`` with ``u`` [rad] held on grid steps
        ``j0..j1-1``; raises :class:`~auvcas.sim.closed_loop.DivergenceError` (first bad sample)
        or :class:`~auvcas.SimulationError` (CVODES failed)."""
        ...


def _first_bad(X: np.ndarray) -> int:
    return int(np.argmax(~(np.abs(X) < DIVERGED_LIMIT).all(axis=1)))


@dataclass
class _RK4Periods:
    step: ca.Function
    key: bool
    grid: TimeGrid
    pp: np.ndarray
    U3: np.ndarray  # (3, n)
    trig: np.ndarray  # (24, n)
    backend: str = "rk4"

    def advance(self, X: np.ndarray, j0: int, j1: int, u: float) -> None:
        g = self.grid
        steps = _MAPS.get(
            (self.key, j1 - j0), lambda L=j1 - j0: self.step.mapaccum("plant_period", L)
        )
        out = steps(X[j0], g.t[j0:j1].reshape(1, -1), g.dt[j0:j1].reshape(1, -1), u,
                    self.U3[:, j0:j1], self.pp, self.trig[:, j0:j1])  # fmt: skip
        X[j0 + 1 : j1 + 1] = np.asarray(out).T
        if not np.all(np.abs(X[j1]) < DIVERGED_LIMIT):
            raise divergence_error(float(g.t[j0 + 1 + _first_bad(X[j0 + 1 : j1 + 1])]))


@dataclass
class _CPeriods:
    lib: c_sampled.CompiledPeriod
    grid: TimeGrid
    pp: np.ndarray
    U3: np.ndarray  # (n, 3), C-contiguous
    trig: np.ndarray  # (n, 24), C-contiguous
    backend: str = "c"

    def advance(self, X: np.ndarray, j0: int, j1: int, u: float) -> None:
        g = self.grid
        bad = self.lib.run(X[j0 : j1 + 1], g.t[j0:j1], g.dt[j0:j1], u, self.U3[j0:j1],
                           self.pp, self.trig[j0:j1])  # fmt: skip
        if bad >= 0:
            raise divergence_error(float(g.t[j0 + bad]))


def _cvodes_dae(actuated: bool) -> dict:
    """The plant ODE in local time ``s = t - a``; ``p = (u, a, U(a), dU/dt, active, pp)``."""
    n_p = 4 + int(actuated)
    s = ca.SX.sym("s")
    Xp = ca.SX.sym("Xp", n_p)
    p = ca.SX.sym("p", 5 + _n_pp(actuated))
    u, a, Ua, slope, active, pp = p[0], p[1], p[2], p[3], p[4], p[5:]
    ode = _plant_rhs(a + s, Xp, u, Ua + slope * s, pp, active)
    return {"t": s, "x": Xp, "p": p, "ode": ode}


def _integrator(actuated: bool, tout: np.ndarray) -> ca.Function:
    # keyed by the output grid to 1e-9 s: periods at different times share one integrator
    # (their local grids differ by round-off ~1e-13 s, a state change ~1e-13 m)
    key = (actuated, tuple(round(float(v), 9) for v in tout))
    return _CVODES.get(
        key,
        lambda: ca.integrator("plant_cvodes", "cvodes", _cvodes_dae(actuated), 0.0, tout,
                              CVODES_OPTIONS),
    )  # fmt: skip


@dataclass
class _CvodesPeriods:
    cl: ClosedLoop
    grid: TimeGrid
    fault_time: float | None
    backend: str = "cvodes"
    _tol: float = field(init=False)

    def __post_init__(self) -> None:
        self._tol = _SNAP * float(self.grid.dt[0])

    def _edges(self, ta: float, tb: float) -> list[float]:
        """``ta``, the speed knots and the fault time inside ``(ta, tb)``, ``tb``."""
        lo, hi = ta + self._tol, tb - self._tol
        inner = {b for b, _ in self.cl.scenario.profile.knots if lo < b < hi}
        tf = self.fault_time
        if tf is not None and lo < tf < hi:
            inner.add(tf)
        return [ta, *sorted(inner), tb]

    def advance(self, X: np.ndarray, j0: int, j1: int, u: float) -> None:
        g, tol = self.grid, self._tol
        actuated = X.shape[1] == 5
        t = g.t[j0 + 1 : j1 + 1]
        x = X[j0]
        edges = self._edges(float(g.t[j0]), float(g.t[j1]))
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            idx = np.flatnonzero((t > a + tol) & (t <= b + tol))
            tout = list(t[idx] - a)
            if idx.size == 0 or abs(t[idx[-1]] - b) > tol:
                tout.append(b - a)  # a knot between samples: integrate to it, don't record
            ((_, _, Ua, slope),) = self.cl.scenario.profile.segments(a, b)
            tf = self.fault_time
            active = 1.0 if tf is not None and a >= tf - 1e-12 else 0.0
            par = np.concatenate([[u, a, Ua, slope, active], self.cl.pp])
            xf = cvodes_solve(_integrator(actuated, np.array(tout)), x, par, a, b)
            X[j0 + 1 + idx] = xf[: idx.size]
            x = xf[-1]
        if not np.all(np.abs(X[j1]) < DIVERGED_LIMIT):
            raise divergence_error(float(g.t[j0 + 1 + _first_bad(X[j0 + 1 : j1 + 1])]))


def rk4_periods(cl: ClosedLoop, grid: TimeGrid, Us: np.ndarray) -> PlantPeriods:
    """The ``"rk4"`` plant integrator of a sampled-data run of ``cl`` on ``grid``.

    ``Us``: surge speeds at the RK4 stage times, ``2N + 1`` values [m/s]
    (:func:`~auvcas.sim.closed_loop.speed_samples`).
    """
    actuated = cl.actuator is not None
    trig = step_trig(grid.t[:-1], grid.dt, cl.pp)
    return _RK4Periods(step=plant_step_function(actuated), key=actuated, grid=grid, pp=cl.pp,
                       U3=stage_speeds(Us), trig=trig)  # fmt: skip


def c_periods(cl: ClosedLoop, grid: TimeGrid, Us: np.ndarray) -> PlantPeriods:
    """The ``"c"`` plant integrator (arguments as :func:`rk4_periods`).

    Raises
    ------
    auvcas.CodegenError
        The library cannot be generated, built or loaded (the backend registry then falls
        back to ``"rk4"``, :mod:`auvcas.sim.backends`).
    """
    actuated = cl.actuator is not None
    step = plant_step_function(actuated)
    lib = c_sampled.compiled_period(("plant", actuated), step, DIVERGED_LIMIT)
    trig = step_trig(grid.t[:-1], grid.dt, cl.pp)
    c = np.ascontiguousarray
    return _CPeriods(lib=lib, grid=grid, pp=c(cl.pp, dtype=float), U3=c(stage_speeds(Us).T),
                     trig=c(trig.T))  # fmt: skip


def cvodes_periods(cl: ClosedLoop, grid: TimeGrid) -> PlantPeriods:
    """The ``"cvodes"`` plant integrator of a sampled-data run of ``cl`` on ``grid``."""
    f = None if cl.actuator is None else cl.actuator.fault
    return _CvodesPeriods(cl=cl, grid=grid, fault_time=None if f is None else float(f.time))
