"""The backends that integrate a prepared run, one object per backend in one registry.

A backend integrates a :class:`~auvcas.sim.closed_loop.PreparedRun` in two shapes: the
continuous loop (:meth:`Backend.mission`, the law evaluated at every integrator stage,
:func:`auvcas.sim.simulation.simulate`) and the plant between control samples of the
sampled-data loop (:meth:`Backend.periods`, :mod:`auvcas.sim.sampled_plant`,
:func:`auvcas.sim.sampled.simulate_realistic`):

* ``"c"``: the RK4 step as generated C, the steps looped in C (:mod:`auvcas.codegen.mission_lib`,
  :mod:`auvcas.codegen.period_lib`); falls back to ``"rk4"`` with a ``RuntimeWarning`` when
  no C compiler is found or the library cannot be built;
* ``"rk4"``: the same classical RK4 step as a CasADi Function, ``mapaccum`` over the steps;
* ``"cvodes"``: CasADi CVODES (:data:`~auvcas.sim.closed_loop.CVODES_OPTIONS`, rtol 1e-10),
  restarted at each depth-command breakpoint, speed knot and fault time and sampled on the
  grid: the reference.

:data:`BACKENDS` is the registry and the list of valid names (the values of
:class:`~auvcas.core.names.BackendName`, which the CLI offers).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from auvcas.codegen import compiler as codegen
from auvcas.codegen import mission_lib as c_backend
from auvcas.core._memo import Memo
from auvcas.core.errors import CodegenError
from auvcas.core.names import DEFAULT_BACKEND, BackendName
from auvcas.model.actuator import ACTUATOR_LAYOUT
from auvcas.sim import sampled_plant
from auvcas.sim.closed_loop import (
    _SNAP,
    CVODES_OPTIONS,
    DIVERGED_LIMIT,
    PLANT_LAYOUT,
    ClosedLoop,
    PreparedRun,
    cvodes_solve,
    divergence_error,
    stage_speeds,
    step_trig,
    warn_c_fallback,
)
from auvcas.sim.sampled_plant import PlantPeriods

__all__ = [
    "BACKENDS",
    "DEFAULT_BACKEND",
    "RK4_CHUNK",
    "Backend",
    "Trajectory",
    "backend",
]


@dataclass(frozen=True)
class Trajectory:
    """What a backend returns for the continuous loop.

    Attributes
    ----------
    X : numpy.ndarray, shape (N+1, n_x)
        Closed-loop state at each sample (plant, controller states, fin angle last).
    delta, theta_d : numpy.ndarray, shape (N+1,)
        The law's stern output [rad] and desired pitch [rad] at each sample.
    z_ref, U : numpy.ndarray, shape (N+1,)
        Depth command [m] and surge speed [m/s] at each sample.
    backend : str
        Backend that ran (``"rk4"`` when ``"c"`` fell back).
    """

    X: np.ndarray
    delta: np.ndarray
    theta_d: np.ndarray
    z_ref: np.ndarray
    U: np.ndarray
    backend: str


class Backend:
    """A simulation backend: the continuous loop and the sampled-data plant of a run."""

    #: The backend's name (a :class:`~auvcas.core.names.BackendName`).
    name: BackendName

    def mission(self, run: PreparedRun) -> Trajectory:
        """Integrate the continuous closed loop of ``run`` on its grid.

        Raises
        ------
        auvcas.SimulationError
            The run diverged (:class:`~auvcas.sim.closed_loop.DivergenceError`, with the
            time) or the integrator failed.
        """
        raise NotImplementedError

    def periods(self, run: PreparedRun) -> PlantPeriods:
        """The plant integrator between control samples of the sampled-data ``run``."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"<auvcas backend {self.name!s}>"


def _fixed_step(run: PreparedRun, X, delta, theta_d, used: str) -> Trajectory:
    return Trajectory(X, delta, theta_d, run.grid.z_ref, run.speeds[0::2], used)


class _RK4(Backend):
    name = BackendName.RK4

    def mission(self, run: PreparedRun) -> Trajectory:
        X, delta, theta_d = _run_rk4(run)
        _check_finite(run.grid.t, X, delta)
        return _fixed_step(run, X, delta, theta_d, str(self.name))

    def periods(self, run: PreparedRun) -> PlantPeriods:
        return sampled_plant.rk4_periods(run.loop, run.grid, run.speeds)


class _C(Backend):
    name = BackendName.C

    def mission(self, run: PreparedRun) -> Trajectory:
        if codegen.find_compiler() is None:
            warn_c_fallback("no C compiler found (gcc/cc, or CC)", stacklevel=4)
            return _RK4().mission(run)
        try:
            X, delta, theta_d = _run_c(run)  # checks divergence step by step
        except CodegenError as exc:
            warn_c_fallback(str(exc), stacklevel=4)
            return _RK4().mission(run)
        return _fixed_step(run, X, delta, theta_d, str(self.name))

    def periods(self, run: PreparedRun) -> PlantPeriods:
        reason = "no C compiler found (gcc/cc, or CC)"
        if codegen.find_compiler() is not None:
            try:
                return sampled_plant.c_periods(run.loop, run.grid, run.speeds)
            except CodegenError as exc:
                reason = str(exc)
        warn_c_fallback(reason, stacklevel=5)
        return _RK4().periods(run)


class _CVODES(Backend):
    name = BackendName.CVODES

    def mission(self, run: PreparedRun) -> Trajectory:
        X, delta, theta_d, z_ref, U = _run_cvodes(run)
        _check_finite(run.grid.t, X, delta)
        return Trajectory(X, delta, theta_d, z_ref, U, str(self.name))

    def periods(self, run: PreparedRun) -> PlantPeriods:
        return sampled_plant.cvodes_periods(run.loop, run.grid)


#: The backends by name, in :class:`~auvcas.core.names.BackendName` order.
BACKENDS: dict[str, Backend] = {str(b.name): b for b in (_C(), _RK4(), _CVODES())}


def backend(name: str | Backend) -> Backend:
    """The backend named ``name`` (or ``name`` itself when it is a :class:`Backend`).

    Raises
    ------
    ValueError
        Unknown name (the message lists the valid ones).
    """
    if isinstance(name, Backend):
        return name
    if not isinstance(name, str) or name not in BACKENDS:
        raise ValueError(f"unknown backend {name!r}; valid backends: {', '.join(BACKENDS)}")
    return BACKENDS[name]


def _check_finite(t: np.ndarray, X: np.ndarray, delta: np.ndarray) -> None:
    # one pass: NaN and inf both fail the comparison
    bad = ~(np.abs(X) < DIVERGED_LIMIT).all(axis=1) | ~np.isfinite(delta)
    if np.any(bad):
        raise divergence_error(float(t[int(np.argmax(bad))]))


#: Steps per ``mapaccum`` Function of the rk4 backend.  Building a mapaccum of n steps
#: costs ~1.3 s at n = 60 000 but ~0.05 s up to a few thousand, so a mission runs as
#: chunks of this size (memoised per graph and size; the same step Function, so the result
#: is the same as one mapaccum).
RK4_CHUNK = 4096

_MAPACCUMS: Memo[ca.Function] = Memo("rk4 mapaccum chunks", maxsize=32)


def _run_rk4(run: PreparedRun) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    cl, grid, Us = run.loop, run.grid, run.speeds
    n = grid.n_steps
    U3 = stage_speeds(Us)
    t0, dt, zs = (a.reshape(1, -1) for a in (grid.t[:-1], grid.dt, grid.z_step))
    trig = step_trig(grid.t[:-1], grid.dt, cl.pp)
    X = np.empty((n + 1, cl.X0.size))
    X[0] = cl.X0
    delta = np.empty(n + 1)
    theta_d = np.empty(n + 1)
    for a in range(0, n, RK4_CHUNK):
        b = min(a + RK4_CHUNK, n)
        mission = _MAPACCUMS.get((cl.key, b - a), lambda m=b - a: cl.step.mapaccum("cl_mission", m))
        Xs, d, th = mission(
            X[a], t0[:, a:b], dt[:, a:b], zs[:, a:b], U3[:, a:b], cl.pc, cl.pp, trig[:, a:b]
        )
        X[a + 1 : b + 1] = np.asarray(Xs).T
        delta[a:b] = np.asarray(d).ravel()
        theta_d[a:b] = np.asarray(th).ravel()
    d_last, th_last = cl.output(grid.t[-1], X[-1], grid.z_ref[-1], Us[-1], cl.pc, cl.pp)
    delta[n], theta_d[n] = float(d_last), float(th_last)
    return X, delta, theta_d


def _run_c(run: PreparedRun) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    cl, grid, Us = run.loop, run.grid, run.speeds
    lib = c_backend.compiled_mission(cl.key, cl.step, cl.output, DIVERGED_LIMIT, cl.signals)
    X, delta, theta_d, bad = lib.run(
        cl.X0, grid.t[:-1], grid.dt, grid.z_step, Us, float(grid.t[-1]),
        float(grid.z_ref[-1]), cl.pc, cl.pp,
    )  # fmt: skip
    if bad >= 0:
        raise divergence_error(float(grid.t[bad]))
    return X, delta, theta_d


def _run_cvodes(
    run: PreparedRun,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    cl, t, dt = run.loop, run.grid.t, run.dt
    sc = cl.scenario
    duration = float(t[-1])
    tt = ca.SX.sym("t")
    X = ca.SX.sym("X", cl.n_x)
    # p = (z_ref, U(a), dU/dt, a, pc, pp): U(t) is linear on each integration segment
    n_pc = cl.pc.size
    p = ca.SX.sym("p", 4 + n_pc + cl.pp.size)
    U_t = p[1] + p[2] * (tt - p[3])
    ode = cl.rhs(tt, X, p[0], U_t, p[4 : 4 + n_pc], p[4 + n_pc :])[0]
    dae = {"t": tt, "x": X, "p": p, "ode": ode}
    breaks = {b for b in sc.depth_steps.times if 0.0 < b < duration - _SNAP * dt}
    breaks |= {k for k, _ in sc.profile.knots if 0.0 < k < duration - _SNAP * dt}
    # a controller whose command jumps at known times (open loop) restarts CVODES there
    jumps = getattr(cl.controller, "breakpoints", None)
    if callable(jumps):
        breaks |= {b for b in jumps() if 0.0 < b < duration - _SNAP * dt}
    t_fault = _fault_time(cl)
    if t_fault is not None and 0.0 < t_fault < duration - _SNAP * dt:
        breaks.add(t_fault)
    edges = [0.0, *sorted(breaks), duration]
    X_out = np.empty((t.size, cl.n_x))
    X_out[0] = cl.X0
    x_cur = cl.X0.copy()
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        z_seg = float(sc.depth_steps.at(a + _SNAP * dt))
        ((_, _, Ua, slope),) = sc.profile.segments(a, b)
        idx = np.flatnonzero((t > a + _SNAP * dt) & (t <= b + _SNAP * dt))
        tout = list(t[idx])
        if idx.size == 0 or abs(t[idx[-1]] - b) > _SNAP * dt:
            tout.append(b)  # breakpoint between samples: integrate to it, don't record it
        integ = ca.integrator("cl_cvodes", "cvodes", dae, a, np.array(tout), CVODES_OPTIONS)
        par = np.concatenate([[z_seg, Ua, slope, a], cl.pc, _segment_pp(cl, t_fault, a)])
        xf = cvodes_solve(integ, x_cur, par, a, b)
        X_out[idx] = xf[: idx.size]
        x_cur = xf[-1]
    z_ref = np.asarray(sc.depth_steps.at(t + _SNAP * dt), dtype=float)
    U = np.asarray(sc.profile.at(t), dtype=float)
    outs = cl.output.map(t.size)(
        t.reshape(1, -1), X_out.T, z_ref.reshape(1, -1), U.reshape(1, -1), cl.pc, cl.pp
    )
    return X_out, np.asarray(outs[0]).ravel(), np.asarray(outs[1]).ravel(), z_ref, U


def _fault_time(cl: ClosedLoop) -> float | None:
    """Start time of the run's stern-plane fault [s], or None."""
    f = None if cl.actuator is None else cl.actuator.fault
    return None if f is None else float(f.time)


def _segment_pp(cl: ClosedLoop, t_fault: float | None, a: float) -> np.ndarray:
    """``pp`` of the CVODES segment starting at ``a``: the fault flag constant on it."""
    if t_fault is None:
        return cl.pp
    pp = cl.pp.copy()
    i = PLANT_LAYOUT.size + ACTUATOR_LAYOUT.slice("t_fault").start
    pp[i] = -1e300 if a >= t_fault - 1e-12 else 1e300
    return pp
