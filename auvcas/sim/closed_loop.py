"""The closed loop of a scenario and a controller, and the one place a run is prepared.

The closed loop is assembled from separate pieces -- the model family's dynamics (the
vehicle's coefficients are a runtime input), the scenario's disturbance ``D_i omega(t)``
and uncertainty ``M Delta(t) N x``, optionally the stern servo, and the controller's CasADi
law (which applies guidance and the stern limit) -- into one right-hand side
``rhs(t, X, z_ref, U, pc, pp)`` with ``X = (x, xc[, delta])`` and ``U`` the surge speed at
``t``, and one classical RK4 step of it.  All numbers of a run enter as the parameter
vectors ``pc`` (controller, a :class:`~auvcas.core.layout.Layout` of the controller) and
``pp`` (:data:`PLANT_LAYOUT`: vehicle coefficients, ``D_i (1,1,1)``, ``M``, ``N``, the
signals) and the speed samples, so the graph depends only on the controller law.

:func:`prepare_run` checks a run's arguments, resolves its controller, builds the loop, the
time grid and the speed samples once (:class:`PreparedRun`); the continuous loop
(:func:`auvcas.sim.simulation.simulate`), the sampled-data loop
(:func:`auvcas.sim.sampled.simulate_realistic`), the Monte Carlo campaign and the
standalone C mission all start from it.  The backends that integrate a prepared run are
:mod:`auvcas.sim.backends`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import io
import math
import os
import re
import sys
import tempfile
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from auvcas.control.base import ControlContext, Controller
from auvcas.control.hinf import HinfController
from auvcas.core._memo import Memo
from auvcas.core._validate import positive_float
from auvcas.core.errors import SimulationError
from auvcas.core.layout import Layout
from auvcas.model.actuator import ACTUATOR_LAYOUT, Actuator, fin_expressions
from auvcas.model.dynamics import model_family
from auvcas.model.speed import SpeedProfile
from auvcas.model.vehicle import VEHICLE_LAYOUT, vehicle_coefficients
from auvcas.sim.scenarios import DepthCommand, Scenario, model_of, resolve_gain

__all__ = [
    "CVODES_OPTIONS",
    "DIVERGED_LIMIT",
    "MAX_STEPS",
    "N_OSC",
    "PAPER_FREQ",
    "PAPER_PHASE",
    "PLANT_LAYOUT",
    "TRIG_PER_OSC",
    "ClosedLoop",
    "DivergenceError",
    "PreparedRun",
    "TimeGrid",
    "actuated_plant_rhs",
    "build_closed_loop",
    "check_steps",
    "check_structure",
    "control_steps",
    "cvodes_solve",
    "disturbance_term",
    "divergence_error",
    "plant_parameters",
    "plant_rhs",
    "plant_structure",
    "prepare_run",
    "scenario_controller",
    "signal_values",
    "speed_samples",
    "stage_signals",
    "stage_speeds",
    "step_trig",
    "time_grid",
    "warn_c_fallback",
]

#: The plant parameter vector ``pp``: the simulated vehicle's coefficients, then the
#: scenario's ``d = D_i (1, 1, 1)``, ``M`` and ``N``, then the signals as oscillators
#: ``y_i(t) = amp_i sin(freq_i t + phase_i)`` [-, rad/s, rad]: ``omega(t) = y_0 (1, 1, 1)``
#: and ``Delta(t) = diag(y_1, y_2, y_3)``.
PLANT_LAYOUT = Layout(
    "plant",
    [
        ("vehicle", VEHICLE_LAYOUT), ("d", 3), ("M", (3, 3)), ("N", (3, 3)),
        ("freq", 4), ("phase", 4), ("amp", 4),
    ],
)  # fmt: skip

#: Number of signal oscillators in ``pp`` (``omega(t)`` and the three entries of Delta).
N_OSC = 4
#: Entries of ``cl_step``'s ``trig`` input per oscillator (:func:`step_trig`).
TRIG_PER_OSC = 6
#: Frequencies [rad/s] of the paper's signals ``omega``, ``Delta_11..33`` (Section 5).
PAPER_FREQ = (1.0, 1.0, 1.0, 2.0)
#: Phases [rad] of the paper's ``omega = sin t`` and ``Delta(t) = diag(sin t, cos t, sin 2t)``.
PAPER_PHASE = (0.0, 0.0, math.pi / 2, 0.0)

#: Most memory one run may take [bytes]: the results, their metrics and the CSV text.
MAX_RUN_BYTES = 4 * 2**30

#: Memory of one run per integration step [bytes]: the tracemalloc peak of a 10^5-step
#: nominal mission, its metrics and its ``to_csv`` is 640 B per step on both the c and the
#: rk4 backend (states, stern angle, theta_D, speeds, and the float-to-text copies).
RUN_BYTES_PER_STEP = 700

#: Most integration steps (or output samples) one run may take, from the byte limit
#: (:data:`MAX_RUN_BYTES` / :data:`RUN_BYTES_PER_STEP`, ~6.1e6); checked before anything
#: is allocated (a 600-s mission at dt = 0.01 s is 60 000 steps; the limit allows
#: dt = 1e-4 s).
MAX_STEPS = MAX_RUN_BYTES // RUN_BYTES_PER_STEP

#: Relative tolerance (in units of dt) used to decide that a time lies on a breakpoint.
_SNAP = 1e-6

#: Magnitude from which a state entry counts as diverged even if still finite.
DIVERGED_LIMIT = 1e12

#: CVODES options of the ``"cvodes"`` backends (continuous and sampled loop): absolute and
#: relative tolerances 1e-12 and 1e-10, and room for long segments.
CVODES_OPTIONS: dict[str, float] = {"abstol": 1e-12, "reltol": 1e-10, "max_num_steps": 1_000_000}


def plant_parameters(sc: Scenario) -> np.ndarray:
    """Plant parameter vector ``pp`` of a scenario (:data:`PLANT_LAYOUT`).

    Absent parts are zero, so a scenario without disturbance or uncertainty needs no
    on/off flag (``omega(t) = A sin(t + phi) (1, 1, 1)`` makes ``D_i omega(t) =
    A sin(t + phi) D_i 1``).  The defaults (``A = 1, phi = 0``; Delta frequencies
    ``(1, 1, 2)``, phases ``(0, pi/2, 0)``) give the paper's ``omega(t) = sin(t) (1,1,1)``
    and ``Delta(t) = diag(sin t, cos t, sin 2t)`` (``cos t`` as ``sin(t + pi/2)``, equal
    to ~1e-16).
    """
    d = np.zeros(3) if sc.disturbance is None else sc.disturbance.Di @ np.ones(3)
    M = N = np.zeros((3, 3))
    freq, phase, amp = list(PAPER_FREQ), list(PAPER_PHASE), [1.0] * N_OSC
    if sc.disturbance is not None:
        amp[0], phase[0] = sc.disturbance.amplitude, sc.disturbance.phase
    if sc.uncertainty is not None:
        M, N = sc.uncertainty.M, sc.uncertainty.N
        freq[1:], phase[1:] = sc.uncertainty.frequencies, sc.uncertainty.phases
    return PLANT_LAYOUT.pack(
        vehicle=vehicle_coefficients(sc.vehicle), d=d, M=M, N=N,
        freq=freq, phase=phase, amp=amp,
    )  # fmt: skip


@dataclass(frozen=True)
class _Graph:
    """CasADi Functions of a closed loop (shared by every run of one controller law)."""

    key: tuple
    rhs: ca.Function
    step: ca.Function
    output: ca.Function
    signals: ca.Function
    n_x: int


@dataclass(frozen=True)
class ClosedLoop:
    """A controller placed in a scenario: the Functions and the numbers of one run.

    Attributes
    ----------
    scenario : Scenario
    controller : Controller
    ctx : ControlContext
    rhs : casadi.Function
        ``rhs(t, X, z_ref, U, pc, pp) -> (Xdot, delta, theta_d)``, ``X = (w, q, theta, z, xc)``.
    step : casadi.Function
        ``cl_step(X, t, dt, z_ref, U[3], pc, pp, trig) -> (X_next, delta, theta_d)``: one
        classical RK4 step with ``z_ref`` held; ``U`` the speeds at ``t``, ``t + dt/2`` and
        ``t + dt``; ``trig`` holds, for each signal ``A sin(f t + phi)`` of ``pp``,
        ``A sin(f t + phi), A cos(f t + phi), sin(f dt/2), cos(f dt/2), sin(f dt),
        cos(f dt)`` (:func:`step_trig`); ``delta``, ``theta_d`` are the law's outputs at
        ``(t, X)``.
    output : casadi.Function
        ``cl_output(t, X, z_ref, U, pc, pp) -> (delta, theta_d)``: the law at one sample.
    signals : casadi.Function
        ``cl_signals(pp) -> (freq[4], phase[4], amp[4])``: the signals of a plant vector
        (what the C loop needs to compute ``trig``).
    pc, pp : numpy.ndarray
        Controller and plant parameter vectors of this run.
    X0 : numpy.ndarray
        Initial closed-loop state (plant then controller states).
    key : tuple
        Value key of the graph (controller law name and state count; plus "actuator").
    actuator : Actuator, optional
        The stern-plane servo (:mod:`auvcas.model.actuator`): then ``X = (x, xc, delta)``
        with the fin angle ``delta`` last, ``pp`` is :data:`PLANT_LAYOUT` then
        :data:`~auvcas.model.actuator.ACTUATOR_LAYOUT`, and the ``delta`` outputs of ``rhs``,
        ``step`` and ``output`` are the law's *command*.
    """

    scenario: Scenario
    controller: Controller
    ctx: ControlContext
    rhs: ca.Function
    step: ca.Function
    output: ca.Function
    pc: np.ndarray
    pp: np.ndarray
    X0: np.ndarray
    key: tuple
    signals: ca.Function
    actuator: Actuator | None = None

    @property
    def n_x(self) -> int:
        """Length of the closed-loop state X (4 plant states + controller states)."""
        return int(self.X0.size)


_GRAPHS: Memo[_Graph] = Memo("closed-loop graphs", maxsize=16)


def signal_values(pl: Any, tt: Any) -> list:
    """``y_i(t) = A_i sin(f_i t + phi_i)`` of the plant's oscillators (symbolic)."""
    return [pl.amp[i] * ca.sin(pl.freq[i] * tt + pl.phase[i]) for i in range(N_OSC)]


#: Entries of ``pp`` whose structural zeros the closed-loop graph drops (d, M, N).
_STRUCTURED = ("d", "M", "N")


def _structured_index() -> np.ndarray:
    """Positions in ``pp`` of the entries of ``d``, ``M``, ``N`` (in that order)."""
    return np.concatenate(
        [np.arange(PLANT_LAYOUT.slice(n).start, PLANT_LAYOUT.slice(n).stop) for n in _STRUCTURED]
    )


def plant_structure(pp: np.ndarray) -> tuple[bool, ...]:
    """Which entries of ``d``, ``M``, ``N`` in a plant vector are non-zero (21 flags).

    The closed-loop graph is specialised to this pattern (part of its key): a structural
    zero costs nothing at run time, e.g. no ``M Delta N x`` products at all in a scenario
    without uncertainty.  Every number stays a runtime input, so one library still serves
    every vehicle, speed and gain of a scenario family.
    """
    vals = np.asarray(pp, dtype=float)[_structured_index()]
    return tuple(bool(v != 0.0) for v in vals)


def check_structure(structure: tuple[bool, ...], pp: np.ndarray) -> None:
    """ValueError if a plant vector -- or any row of an array of them -- has a non-zero
    where the graph's ``structure`` has a zero."""
    vals = np.atleast_2d(np.asarray(pp, dtype=float))[:, _structured_index()]
    if np.any((vals != 0.0) & ~np.asarray(structure, dtype=bool)):
        raise ValueError(
            "plant vector has disturbance/uncertainty entries that the closed-loop graph "
            "was built without (build the loop from this scenario)"
        )


def _masked(pl: Any, structure: tuple[bool, ...] | None) -> tuple[Any, Any, Any]:
    if structure is None:
        return pl.d, pl.M, pl.N
    flags = iter(structure)
    d = ca.vertcat(*[pl.d[i] if next(flags) else 0 for i in range(3)])
    M, N = (
        ca.vertcat(*[ca.horzcat(*[m[i, j] if next(flags) else 0 for j in range(3)])
                     for i in range(3)])
        for m in (pl.M, pl.N)
    )  # fmt: skip
    return d, M, N


def disturbance_term(pl: Any, x3: Any, y: list, structure: tuple[bool, ...] | None = None) -> Any:
    """``D_i omega(t) + M Delta(t) N x``: ``omega = y_0 (1, 1, 1)``, ``Delta = diag(y_1..3)``.

    With ``structure`` (:func:`plant_structure`) the zero entries of ``d``, ``M``, ``N``
    are structural zeros of the expression (CasADi drops the products).
    """
    d, M, N = _masked(pl, structure)
    Delta_Nx = ca.vertcat(*y[1:]) * ca.mtimes(N, x3)
    return y[0] * d + ca.mtimes(M, Delta_Nx)


def stage_signals(trig: Any) -> list[list]:
    """The oscillators at t, t + dt/2 and t + dt from ``cl_step``'s ``trig`` input.

    Each signal's quadrature pair ``A sin(theta), A cos(theta)`` at t comes in, with sin/cos
    of ``f_i dt/2`` and ``f_i dt`` (:func:`step_trig`; the C loop computes the dt parts only
    when dt changes); the later stages follow by the angle-addition theorem (exact
    identities, round-off ~1e-16) instead of two more sincos per signal.
    """
    stages: list[list] = [[], [], []]
    for i in range(N_OSC):
        s0, c0, sh, ch, sf, cf = (trig[TRIG_PER_OSC * i + j] for j in range(TRIG_PER_OSC))
        for stage, y in zip(stages, (s0, s0 * ch + c0 * sh, s0 * cf + c0 * sf), strict=True):
            stage.append(y)
    return stages


def _signals_function(pp: Any) -> ca.Function:
    pl = PLANT_LAYOUT.unpack(pp[: PLANT_LAYOUT.size])
    return ca.Function(
        "cl_signals", [pp], [pl.freq, pl.phase, pl.amp], ["pp"], ["freq", "phase", "amp"]
    )


def plant_rhs(
    t: Any,
    x: Any,
    delta: Any,
    U: Any,
    pp: Any,
    y: list | None = None,
    structure: tuple[bool, ...] | None = None,
) -> Any:
    """``x'`` of the plant (w, q, theta, z) at stern angle ``delta`` (symbolic): the model
    of ``pp``'s vehicle plus the disturbance and uncertainty (:func:`disturbance_term`).

    ``pp`` starts with :data:`PLANT_LAYOUT`; ``y`` the oscillator values at ``t`` if the
    caller has them (the RK4 stages), else ``A sin(f t + phi)``.
    """
    pl = PLANT_LAYOUT.unpack(pp[: PLANT_LAYOUT.size])
    xdot = model_family().dynamics(x, delta, U, pl.vehicle.vector)
    extra = disturbance_term(pl, x[:3], signal_values(pl, t) if y is None else y, structure)
    return xdot + ca.vertcat(extra, 0)


def stage_speeds(Us: np.ndarray) -> np.ndarray:
    """The ``U[3]`` inputs of every step, shape (3, N): the speeds at ``t_k``,
    ``t_k + dt_k / 2`` and ``t_(k+1)`` from :func:`speed_samples`' 2N + 1 values [m/s]."""
    return np.stack([Us[0:-1:2], Us[1::2], Us[2::2]])


def actuated_plant_rhs(
    t: ca.SX,
    x: ca.SX,
    fin: ca.SX,
    u: ca.SX,
    U: ca.SX,
    pp: ca.SX,
    active: ca.SX,
    y=None,
    structure: tuple[bool, ...] | None = None,
) -> tuple[ca.SX, ca.SX]:
    """Plant with the stern-plane servo: ``(xdot[4], fin_dot)`` (symbolic).

    ``pp`` is :data:`PLANT_LAYOUT` then :data:`~auvcas.model.actuator.ACTUATOR_LAYOUT`; ``u`` is
    the law's command, ``fin`` the fin angle state, ``active`` the fault flag (0 or 1),
    ``y`` the oscillator values at ``t`` optionally passed in.  Disturbance and
    uncertainty as in the ideal loop (``structure``: :func:`disturbance_term`).
    """
    fin_dot, delta_plant = fin_expressions(fin, u, pp[PLANT_LAYOUT.size :], active)
    return plant_rhs(t, x, delta_plant, U, pp, y, structure), fin_dot


def _build_graph(
    key: tuple, law: ca.Function, n_c: int, structure: tuple[bool, ...], actuated: bool
) -> _Graph:
    """The Functions of a closed loop: ``cl_rhs``, the RK4 step ``cl_step``, ``cl_output``.

    ``X = (x, xc)``, and with ``actuated`` the fin angle last, ``X = (x, xc, delta)``: then
    ``pp`` is :data:`PLANT_LAYOUT` then :data:`~auvcas.model.actuator.ACTUATOR_LAYOUT`, the
    ``delta`` outputs are the law's command, and the fault flag is ``t >= t_fault`` in
    ``rhs`` (CVODES restarts at ``t_fault`` and sets the flag per segment) and ``t + dt/2
    >= t_fault`` for all four stages of ``step`` (the switch happens at the first step
    starting at or after ``t_fault``: exact for a fault time on the grid).
    """
    n_x = 4 + n_c + int(actuated)
    n_p = law.size1_in(5)
    t = ca.SX.sym("t")
    dt = ca.SX.sym("dt")
    X = ca.SX.sym("X", n_x)
    z_ref = ca.SX.sym("z_ref")
    U = ca.SX.sym("U")
    pc = ca.SX.sym("pc", n_p)
    pp = ca.SX.sym("pp", PLANT_LAYOUT.size + (ACTUATOR_LAYOUT.size if actuated else 0))

    def fault_flag(tt):
        if not actuated:
            return None
        return ca.if_else(tt >= ACTUATOR_LAYOUT.unpack(pp[PLANT_LAYOUT.size :]).t_fault, 1, 0)

    def rhs_expr(tt, XX, UU, active=None, trig=None):
        # trig: the oscillator values at tt, which the RK4 step passes in
        x = XX[:4]
        xc = XX[4 : 4 + n_c]
        delta, xc_dot, theta_d = law(tt, x, xc, z_ref, UU, pc)
        if not actuated:
            xdot = plant_rhs(tt, x, delta, UU, pp, trig, structure)
            return ca.vertcat(xdot, xc_dot), delta, theta_d
        fin = XX[4 + n_c]
        xdot, fin_dot = actuated_plant_rhs(tt, x, fin, delta, UU, pp, active, trig, structure)
        return ca.vertcat(xdot, xc_dot, fin_dot), delta, theta_d

    io = ["t", "X", "z_ref", "U", "pc", "pp"]
    Xdot, delta, theta_d = rhs_expr(t, X, U, fault_flag(t))
    rhs = ca.Function(
        "cl_rhs", [t, X, z_ref, U, pc, pp], [Xdot, delta, theta_d], io,
        ["Xdot", "delta", "theta_d"], {"cse": True},
    )  # fmt: skip
    trig = ca.SX.sym("trig", TRIG_PER_OSC * N_OSC)
    U3 = ca.SX.sym("U", 3)
    stages = stage_signals(trig)
    act = fault_flag(t + dt / 2)
    k1, delta0, theta_d0 = rhs_expr(t, X, U3[0], act, stages[0])
    k2 = rhs_expr(t + dt / 2, X + dt / 2 * k1, U3[1], act, stages[1])[0]
    k3 = rhs_expr(t + dt / 2, X + dt / 2 * k2, U3[1], act, stages[1])[0]
    k4 = rhs_expr(t + dt, X + dt * k3, U3[2], act, stages[2])[0]
    X_next = X + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    step = ca.Function(
        "cl_step",
        [X, t, dt, z_ref, U3, pc, pp, trig],
        [X_next, delta0, theta_d0],
        ["X", "t", "dt", "z_ref", "U", "pc", "pp", "trig"],
        ["X_next", "delta", "theta_d"],
        {"cse": True},  # shares sin/cos of theta and t between model, law and RK4 stages
    )
    output = ca.Function(
        "cl_output", [t, X, z_ref, U, pc, pp], [delta, theta_d], io, ["delta", "theta_d"],
        {"cse": True},
    )  # fmt: skip
    return _Graph(
        key=key, rhs=rhs, step=step, output=output, signals=_signals_function(pp), n_x=n_x
    )


def scenario_controller(sc: Scenario) -> HinfController:
    """The H-inf controller with the scenario's gain: what a run without a controller uses.

    ``sc.gain`` when the scenario has one; otherwise the gain of the LMI layer
    (:func:`~auvcas.sim.scenarios.resolve_gain`, which solves an SDP once per design case
    and caches it).
    """
    return HinfController(resolve_gain(sc))


def build_closed_loop(
    sc: Scenario, controller: Controller, actuator: Actuator | None = None
) -> ClosedLoop:
    """Assemble the closed loop of ``controller`` in scenario ``sc``.

    The CasADi graph is built once per controller law (its name and state count) and
    structure of the scenario's disturbance and uncertainty matrices
    (:func:`plant_structure`), and reused for every vehicle, gain and speed profile.  With
    an ``actuator`` a separate graph (key ``(..., "actuator")``) carries the fin angle as
    the last state; without one the loop is exactly the ideal one.  Nothing is solved
    here: a run without a controller of its own takes :func:`scenario_controller`'s, in
    :func:`prepare_run`.
    """
    if not isinstance(sc, Scenario):
        raise ValueError(f"scenario must be an auvcas.Scenario, got {type(sc).__name__}")
    if controller is None:
        raise ValueError(
            "build_closed_loop needs a controller (scenario_controller(sc): the "
            "scenario's H-inf gain)"
        )
    U0 = float(sc.profile.at(0.0))
    tr = sc.trim
    ctx = ControlContext(
        model=model_of(sc.controller_vehicle),
        surge=U0,
        guidance=sc.guidance,
        stern_limit=sc.controller_vehicle.stern_limit,
        point=(0.0, 0.0, 0.0) if tr is None else tr.point,
        trim_delta=None if tr is None else tr.delta,
    )
    n_c = int(controller.n_states())
    law = controller.law()
    pp = plant_parameters(sc)
    structure = plant_structure(pp)
    actuated = actuator is not None
    key = (law.name(), n_c, structure, *(("actuator",) if actuated else ()))
    g = _GRAPHS.get(key, lambda: _build_graph(key, law, n_c, structure, actuated))
    pc = np.asarray(controller.parameters(ctx), dtype=float).reshape(-1)
    x0 = np.asarray(sc.x0, dtype=float)
    xc0 = np.asarray(controller.initial_state(x0, ctx), dtype=float).reshape(-1)
    if xc0.size != n_c:
        raise ValueError(f"controller initial state has {xc0.size} entries, expected {n_c}")
    X0 = np.concatenate([x0, xc0])
    if actuator is not None:
        pp = np.concatenate([pp, actuator.parameters(sc.vehicle.stern_limit)])
        X0 = np.append(X0, 0.0)  # the fin starts at 0 rad
    return ClosedLoop(
        scenario=sc,
        controller=controller,
        ctx=ctx,
        rhs=g.rhs,
        step=g.step,
        output=g.output,
        pc=pc,
        pp=pp,
        X0=X0,
        key=key,
        actuator=actuator,
        signals=g.signals,
    )


@dataclass(frozen=True)
class TimeGrid:
    """Sample times of a fixed-step run.

    Attributes
    ----------
    t : numpy.ndarray, shape (N+1,)
        Sample times [s]; ``t[k] = k dt`` (the last step is shortened when ``duration`` is
        not a multiple of ``dt``, so that ``t[-1] = duration``).
    dt : numpy.ndarray, shape (N,)
        Length of each step [s].
    z_step : numpy.ndarray, shape (N,)
        Depth command held during each step: the command's value at the step's start.
    z_ref : numpy.ndarray, shape (N+1,)
        Depth command at each sample.
    """

    t: np.ndarray
    dt: np.ndarray
    z_step: np.ndarray
    z_ref: np.ndarray

    @property
    def n_steps(self) -> int:
        """Number of steps N."""
        return int(self.dt.size)


def check_steps(dt: float, duration: float) -> int:
    """Number of steps of a run, checked against :data:`MAX_STEPS` before anything is allocated.

    Raises
    ------
    ValueError
        If ``duration / dt`` exceeds :data:`MAX_STEPS` (the message names ``--dt`` and
        ``--duration``), or is not a finite number.
    """
    n = duration / dt
    if not math.isfinite(n) or n > MAX_STEPS:
        raise ValueError(
            f"duration {duration:g} s / dt {dt:g} s = {n:.3g} steps exceeds the limit of "
            f"{MAX_STEPS:.0e} steps (~{RUN_BYTES_PER_STEP} B each, {MAX_RUN_BYTES / 2**30:g} GiB "
            "per run); use a larger --dt or a shorter --duration"
        )
    return max(1, math.ceil(n - 1e-9 * n))


@functools.lru_cache(maxsize=16)
def speed_samples(speed: SpeedProfile, dt: float, duration: float) -> np.ndarray:
    """Surge speeds at the RK4 stage times of a run's grid, ``2N + 1`` values [m/s].

    Entry ``2k`` is ``U(t_k)``, ``2k + 1`` is ``U(t_k + dt_k / 2)``, ``2N`` is
    ``U(duration)``.  Memoised per (speed profile, dt, duration) and read-only.
    """
    g = _grid(DepthCommand(), dt, duration)  # the times do not depend on the depth command
    n = g.n_steps
    if speed.is_constant:
        out = np.full(2 * n + 1, speed.knots[0][1])
    else:
        times = np.empty(2 * n + 1)
        times[0::2] = g.t
        times[1::2] = g.t[:-1] + g.dt / 2
        out = np.asarray(speed.at(times), dtype=float)
    out.setflags(write=False)
    return out


def time_grid(sc: Scenario, dt: float, duration: float) -> TimeGrid:
    """Fixed-step grid and held depth command of a run.

    Within each step the command is held at the value of the depth-command segment containing
    the step's start; a time within ``1e-6 dt`` below a breakpoint counts as on it (so
    ``k * 0.01`` round-off never picks the old segment).  With breakpoints on grid points
    (200 s and 400 s for any dt dividing them) the command is exact; otherwise the switch
    is delayed to the first sample after the breakpoint (an error of less than one step).

    Grids are memoised per (depth command, dt, duration) and their arrays are read-only: the
    results of runs on the same grid share them (a 600-s grid costs ~0.7 ms and ~2 MB of
    fresh pages to build).
    """
    return _grid(sc.depth_steps, float(dt), float(duration))


@functools.lru_cache(maxsize=16)
def _grid(command: DepthCommand, dt: float, duration: float) -> TimeGrid:
    n_float = duration / dt
    n = round(n_float)
    if n >= 1 and abs(n - n_float) <= 1e-9 * n_float:
        t = np.arange(n + 1) * dt
        steps = np.full(n, dt)
    else:
        n = math.ceil(n_float)
        t = np.append(np.arange(n) * dt, duration)
        steps = np.diff(t)
    z_ref = np.asarray(command.at(t + _SNAP * dt), dtype=float)
    z_step = z_ref[:-1]
    for a in (t, steps, z_ref, z_step):
        a.setflags(write=False)
    return TimeGrid(t=t, dt=steps, z_step=z_step, z_ref=z_ref)


def control_steps(control_rate: float, dt: float) -> int:
    """Plant steps per control period, ``m = (1 / f_s) / dt``; ValueError if not whole.

    Examples
    --------
    >>> control_steps(10.0, 0.01)
    10
    """
    h = 1.0 / positive_float("control rate", control_rate)
    m = round(h / dt)
    if m < 1 or abs(m * dt - h) > 1e-9 * h:
        raise ValueError(
            f"control period 1/{control_rate:g} Hz = {h:g} s is not a whole multiple of "
            f"dt = {dt:g} s; choose dt = h / m"
        )
    return m


@dataclass(frozen=True)
class PreparedRun:
    """A run ready for a backend: its scenario, closed loop, time grid and speed samples.

    Attributes
    ----------
    scenario : Scenario
        The run's scenario (with the ``speed`` override of :func:`prepare_run` applied).
    loop : ClosedLoop
        The closed loop of the run's controller.
    grid : TimeGrid
        The fixed-step grid and held depth command (the output grid of CVODES).
    speeds : numpy.ndarray, shape (2N+1,)
        Surge speeds at the RK4 stage times [m/s] (:func:`speed_samples`).
    dt, duration : float
        Step (output interval for CVODES) and mission length [s].
    control_steps : int or None
        Plant steps per control period of a sampled-data run (:func:`control_steps`);
        None for the continuous loop.
    """

    scenario: Scenario
    loop: ClosedLoop
    grid: TimeGrid
    speeds: np.ndarray
    dt: float
    duration: float
    control_steps: int | None = None


def prepare_run(
    scenario: Scenario,
    controller: Controller | None,
    *,
    dt: float,
    duration: float | None = None,
    speed: SpeedProfile | None = None,
    actuator: Actuator | None = None,
    control_rate: float | None = None,
) -> PreparedRun:
    """Check a run's arguments and build its closed loop, time grid and speed samples.

    Every check runs before anything is built, and nothing is allocated for a run of more
    than :data:`MAX_STEPS` steps.

    Parameters
    ----------
    scenario : Scenario
    controller : Controller or None
        None: :func:`scenario_controller` (H-inf with the scenario's gain, which solves
        the LMI when the scenario carries no gain).
    dt : float
        Step [s], ``0 < dt <= duration``.
    duration : float, optional
        Mission length [s], > 0; default ``scenario.duration``.
    speed : SpeedProfile, optional
        Replaces the scenario's surge speed profile (the gain stays the scenario's).
    actuator : Actuator, optional
        Stern servo in the loop (:func:`build_closed_loop`).
    control_rate : float, optional
        Controller rate f_s [Hz] of a sampled-data run; ``1 / f_s`` must be a whole
        multiple of ``dt``.

    Raises
    ------
    ValueError
        Not a :class:`Scenario`, bad ``dt``, ``duration`` or control rate, or more than
        :data:`MAX_STEPS` steps.
    """
    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario must be an auvcas.Scenario, got {type(scenario).__name__}")
    if speed is not None:
        scenario = dataclasses.replace(scenario, speed=speed)
    duration = scenario.duration if duration is None else positive_float("duration", duration)
    dt = positive_float("dt", dt)
    if dt > duration:
        raise ValueError(f"dt must be <= duration ({duration:g} s), got {dt!r}")
    check_steps(dt, duration)
    m = None if control_rate is None else control_steps(control_rate, dt)
    if controller is None:
        controller = scenario_controller(scenario)
    return PreparedRun(
        scenario=scenario,
        loop=build_closed_loop(scenario, controller, actuator),
        grid=time_grid(scenario, dt, duration),
        speeds=speed_samples(scenario.profile, dt, duration),
        dt=dt,
        duration=duration,
        control_steps=m,
    )


class DivergenceError(SimulationError):
    """A run that diverged: a state entry reached :data:`DIVERGED_LIMIT` or became NaN,
    or the stern command became non-finite.

    Attributes
    ----------
    time : float
        First sample time at which it was seen [s].
    """

    def __init__(self, message: str, time: float) -> None:
        super().__init__(message)
        self.time = time


def divergence_error(t: float) -> DivergenceError:
    """The error of a run that diverged at time ``t`` [s] (also raised by the C loop)."""
    return DivergenceError(
        f"simulation diverged (non-finite or |x| > {DIVERGED_LIMIT:g}) at t = {t:.6g} s", t
    )


def step_trig(
    t: np.ndarray | float, dt: np.ndarray | float, pp: np.ndarray | None = None
) -> np.ndarray:
    """The ``trig`` input of ``cl_step``: for each signal ``A sin(f t + phi)`` of ``pp``
    (``PLANT_LAYOUT`` ``freq, phase, amp``) rows ``A sin(f t + phi), A cos(f t + phi),
    sin(f dt/2), cos(f dt/2), sin(f dt), cos(f dt)``.

    The rk4 backend evaluates them here for every step; the C loop computes the same values
    itself (``auvcas/c/auvcas_trig.h``: by rotation between exact anchors, to ~1e-13).

    Parameters
    ----------
    t, dt : array_like
        Step start times [s] and step lengths [s] (broadcast together).
    pp : numpy.ndarray, optional
        Plant parameter vector; default: the paper's signals (:data:`PAPER_FREQ`,
        :data:`PAPER_PHASE`, amplitude 1).

    Returns
    -------
    numpy.ndarray, shape (24,) or (24, N)
    """
    t, dt = np.broadcast_arrays(np.asarray(t, dtype=float), np.asarray(dt, dtype=float))
    if pp is None:
        freq, phase, amp = PAPER_FREQ, PAPER_PHASE, (1.0,) * N_OSC
    else:
        pl = PLANT_LAYOUT.unpack(np.asarray(pp, dtype=float)[: PLANT_LAYOUT.size])
        freq, phase, amp = pl.freq, pl.phase, pl.amp
    rows = []
    for f, ph, a in zip(freq, phase, amp, strict=True):
        arg = f * t + ph
        rows += [a * np.sin(arg), a * np.cos(arg), np.sin(f * dt / 2), np.cos(f * dt / 2)]
        rows += [np.sin(f * dt), np.cos(f * dt)]
    return np.stack(rows)


def cvodes_solve(
    integ: ca.Function, x0: np.ndarray, p: np.ndarray, a: float, b: float
) -> np.ndarray:
    """States of a CVODES ``integ`` on its output grid, ``(n_out, n_x)``; ``[a, b]`` [s] is
    the segment it covers (for the message).

    Raises
    ------
    auvcas.SimulationError
        One line: where CVODES stopped and its flag (SUNDIALS' own output is swallowed).
    """
    try:
        with _c_stderr() as said:  # SUNDIALS prints its own line; we say it once
            xf = np.asarray(integ(x0=x0, p=p)["xf"])
    except RuntimeError as exc:
        raise SimulationError(_cvodes_reason(str(exc) + "\n" + said.text, a, b)) from None
    return xf.reshape(np.size(x0), -1).T


class _Captured:
    text = ""


@contextlib.contextmanager
def _c_stderr() -> Iterator[_Captured]:
    """Capture what C code (SUNDIALS) writes to file descriptor 2 while the block runs.

    Process-wide for the duration of one CVODES segment: output of other threads to fd 2
    in that window goes to the capture too (and is re-emitted on success).
    """
    box = _Captured()
    py = io.StringIO()  # CasADi's Python bindings print through sys.stderr
    try:
        saved = os.dup(2)
    except OSError:  # no stderr at all
        with contextlib.redirect_stderr(py):
            yield box
        box.text = py.getvalue()
        return
    with tempfile.TemporaryFile() as tmp:
        if sys.stderr is not None:
            sys.stderr.flush()
        os.dup2(tmp.fileno(), 2)
        ok = False
        try:
            with contextlib.redirect_stderr(py):
                yield box
            ok = True
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            box.text = tmp.read().decode("utf-8", errors="replace") + py.getvalue()
            if ok and box.text and sys.stderr is not None:
                sys.stderr.write(box.text)


def _cvodes_reason(text: str, a: float, b: float) -> str:
    """One line: where CVODES stopped and its flag (e.g. CV_TOO_MUCH_WORK)."""
    flag = re.search(r"(CV_[A-Z_]+)", text)
    at = re.search(r"At t\s*=\s*([-+0-9.eE]+)", text)
    where = f"at t = {float(at.group(1)):.6g} s" if at else f"on [{a:g}, {b:g}] s"
    what = flag.group(1) if flag else (text.strip().splitlines() or ["unknown failure"])[-1]
    return f"CVODES failed {where} ({what}); the run probably diverged"


def warn_c_fallback(reason: str, *, stacklevel: int) -> None:
    """The ``RuntimeWarning`` of a ``"c"`` run that falls back to ``"rk4"`` (``reason``);
    ``stacklevel`` points it at the caller of ``simulate`` or ``simulate_realistic``."""
    warnings.warn(
        f"C backend unavailable ({reason}); falling back to the rk4 backend",
        RuntimeWarning,
        stacklevel=stacklevel,
    )
