"""Closed-loop simulation of a scenario with a controller on three agreeing backends.

The closed loop is assembled from separate pieces -- the model family's dynamics (the
vehicle's coefficients are a runtime input), the scenario's disturbance ``D_i omega(t)``
and uncertainty ``M Delta(t) N x``, and the controller's CasADi law (which applies
guidance and the stern limit) -- into one right-hand side
``rhs(t, X, z_ref, U, pc, pp)`` with ``X = (x, xc)`` and ``U`` the surge speed at ``t``.
All numbers of a run enter as the parameter vectors ``pc`` (controller, a
:class:`~auvcas.core.layout.Layout` of the controller) and ``pp`` (:data:`PLANT_LAYOUT`:
vehicle coefficients, ``D_i (1,1,1)``, ``M``, ``N``) and the speed samples, so the graph
depends only on the controller law.  Backends: ``"cvodes"`` (CasADi CVODES, rtol 1e-10,
reset at each depth-command breakpoint and speed knot: the reference), ``"rk4"`` (one RK4
step as a CasADi Function, ``mapaccum`` over the horizon) and ``"c"`` (that step as
generated, compiled C driven by a C loop, :mod:`auvcas.codegen.mission_lib`).  :func:`simulate`
returns one :class:`SimulationResult`.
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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import casadi as ca
import numpy as np

from auvcas.codegen import compiler as codegen
from auvcas.codegen import mission_lib as c_backend
from auvcas.control.base import ControlContext, Controller
from auvcas.control.hinf import HinfController
from auvcas.core._io import atomic_write_text
from auvcas.core._memo import Memo
from auvcas.core._validate import positive_float
from auvcas.core.errors import CodegenError, SimulationError
from auvcas.core.layout import Layout
from auvcas.core.names import BACKEND_NAMES, DEFAULT_DT
from auvcas.model.actuator import ACTUATOR_LAYOUT, Actuator, fin_expressions
from auvcas.model.dynamics import STATE_LABELS, model_family
from auvcas.model.speed import SpeedProfile
from auvcas.model.vehicle import VEHICLE_LAYOUT, vehicle_coefficients
from auvcas.sim.scenarios import DepthCommand, Scenario, model_of, resolve_gain

__all__ = [
    "BACKENDS",
    "CVODES_OPTIONS",
    "DIVERGED_LIMIT",
    "MAX_STEPS",
    "N_OSC",
    "PAPER_FREQ",
    "PAPER_PHASE",
    "TRIG_PER_OSC",
    "DivergenceError",
    "PLANT_LAYOUT",
    "ClosedLoop",
    "SimulationResult",
    "TimeGrid",
    "actuated_plant_rhs",
    "build_closed_loop",
    "cvodes_solve",
    "divergence_error",
    "check_structure",
    "plant_parameters",
    "plant_rhs",
    "plant_structure",
    "simulate",
    "disturbance_term",
    "signal_values",
    "stage_signals",
    "stage_speeds",
    "step_trig",
    "time_grid",
    "warn_c_fallback",
]

Backend = Literal["c", "rk4", "cvodes"]

#: Valid backend names of :func:`simulate`.
BACKENDS: tuple[str, ...] = BACKEND_NAMES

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


def _build_graph(key: tuple, law: ca.Function, n_c: int, structure: tuple[bool, ...]) -> _Graph:
    n_x = 4 + n_c
    n_p = law.size1_in(5)
    t = ca.SX.sym("t")
    dt = ca.SX.sym("dt")
    X = ca.SX.sym("X", n_x)
    z_ref = ca.SX.sym("z_ref")
    U = ca.SX.sym("U")
    pc = ca.SX.sym("pc", n_p)
    pp = ca.SX.sym("pp", PLANT_LAYOUT.size)

    def rhs_expr(tt, XX, UU, trig=None):
        # trig: the oscillator values at tt, which the RK4 step passes in
        x = XX[:4]
        xc = XX[4:]
        delta, xc_dot, theta_d = law(tt, x, xc, z_ref, UU, pc)
        xdot = plant_rhs(tt, x, delta, UU, pp, trig, structure)
        return ca.vertcat(xdot, xc_dot), delta, theta_d

    Xdot, delta, theta_d = rhs_expr(t, X, U)
    rhs = ca.Function(
        "cl_rhs",
        [t, X, z_ref, U, pc, pp],
        [Xdot, delta, theta_d],
        ["t", "X", "z_ref", "U", "pc", "pp"],
        ["Xdot", "delta", "theta_d"],
        {"cse": True},
    )
    trig = ca.SX.sym("trig", TRIG_PER_OSC * N_OSC)
    U3 = ca.SX.sym("U", 3)
    stages = stage_signals(trig)
    k1, delta0, theta_d0 = rhs_expr(t, X, U3[0], stages[0])
    k2 = rhs_expr(t + dt / 2, X + dt / 2 * k1, U3[1], stages[1])[0]
    k3 = rhs_expr(t + dt / 2, X + dt / 2 * k2, U3[1], stages[1])[0]
    k4 = rhs_expr(t + dt, X + dt * k3, U3[2], stages[2])[0]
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
        "cl_output",
        [t, X, z_ref, U, pc, pp],
        [delta, theta_d],
        ["t", "X", "z_ref", "U", "pc", "pp"],
        ["delta", "theta_d"],
        {"cse": True},
    )
    return _Graph(
        key=key, rhs=rhs, step=step, output=output, signals=_signals_function(pp), n_x=n_x
    )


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


def _build_actuated_graph(
    key: tuple, law: ca.Function, n_c: int, structure: tuple[bool, ...]
) -> _Graph:
    """The closed loop with the fin angle as its last state (same signatures as ideal).

    The fault flag is ``t >= t_fault`` in ``rhs`` (CVODES restarts at ``t_fault`` and
    sets the flag per segment, see :func:`_run_cvodes`) and ``t + dt/2 >= t_fault`` for all
    four stages of ``step`` (the switch happens at the first step starting at or after
    ``t_fault``: exact for a fault time on the grid).
    """
    n_x = 5 + n_c
    n_pp = PLANT_LAYOUT.size + ACTUATOR_LAYOUT.size
    t, dt, z_ref, U = (ca.SX.sym(n) for n in ("t", "dt", "z_ref", "U"))
    X = ca.SX.sym("X", n_x)
    pc = ca.SX.sym("pc", law.size1_in(5))
    pp = ca.SX.sym("pp", n_pp)
    t_fault = ACTUATOR_LAYOUT.unpack(pp[PLANT_LAYOUT.size :]).t_fault

    def rhs_expr(tt, XX, UU, active, y=None):
        x, xc, fin = XX[:4], XX[4 : 4 + n_c], XX[4 + n_c]
        u, xc_dot, theta_d = law(tt, x, xc, z_ref, UU, pc)
        xdot, fin_dot = actuated_plant_rhs(tt, x, fin, u, UU, pp, active, y, structure)
        return ca.vertcat(xdot, xc_dot, fin_dot), u, theta_d

    Xdot, u, theta_d = rhs_expr(t, X, U, ca.if_else(t >= t_fault, 1, 0))
    io = ["t", "X", "z_ref", "U", "pc", "pp"]
    rhs = ca.Function(
        "cl_rhs", [t, X, z_ref, U, pc, pp], [Xdot, u, theta_d], io,
        ["Xdot", "delta", "theta_d"], {"cse": True},
    )  # fmt: skip
    trig = ca.SX.sym("trig", TRIG_PER_OSC * N_OSC)
    U3 = ca.SX.sym("U", 3)
    y0, y1, y2 = stage_signals(trig)
    act = ca.if_else(t + dt / 2 >= t_fault, 1, 0)
    k1, u0, th0 = rhs_expr(t, X, U3[0], act, y0)
    k2 = rhs_expr(t + dt / 2, X + dt / 2 * k1, U3[1], act, y1)[0]
    k3 = rhs_expr(t + dt / 2, X + dt / 2 * k2, U3[1], act, y1)[0]
    k4 = rhs_expr(t + dt, X + dt * k3, U3[2], act, y2)[0]
    step = ca.Function(
        "cl_step", [X, t, dt, z_ref, U3, pc, pp, trig],
        [X + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4), u0, th0],
        ["X", "t", "dt", "z_ref", "U", "pc", "pp", "trig"], ["X_next", "delta", "theta_d"],
        {"cse": True},
    )  # fmt: skip
    output = ca.Function(
        "cl_output", [t, X, z_ref, U, pc, pp], [u, theta_d], io, ["delta", "theta_d"],
        {"cse": True},
    )  # fmt: skip
    return _Graph(
        key=key, rhs=rhs, step=step, output=output, signals=_signals_function(pp), n_x=n_x
    )


def build_closed_loop(
    sc: Scenario, controller: Controller | None = None, actuator: Actuator | None = None
) -> ClosedLoop:
    """Assemble the closed loop of ``controller`` (default: H-inf with the scenario's gain).

    The CasADi graph is built once per controller law (its name and state count) and
    structure of the scenario's disturbance and uncertainty matrices
    (:func:`plant_structure`), and reused for every vehicle, gain and speed profile.  With
    an ``actuator`` a separate graph (key ``(..., "actuator")``) carries the fin angle as
    the last state; without one the loop is exactly the ideal one.
    """
    if not isinstance(sc, Scenario):
        raise ValueError(f"scenario must be an auvcas.Scenario, got {type(sc).__name__}")
    if controller is None:
        controller = HinfController(resolve_gain(sc))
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
    key = (law.name(), n_c, structure)
    if actuator is not None:
        key = (*key, "actuator")
        g = _GRAPHS.get(key, lambda: _build_actuated_graph(key, law, n_c, structure))
    else:
        g = _GRAPHS.get(key, lambda: _build_graph(key, law, n_c, structure))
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


def check_steps(dt: float, duration: float, limit: int = MAX_STEPS) -> int:
    """Number of steps of a run, checked against ``limit`` before anything is allocated.

    Raises
    ------
    ValueError
        If ``duration / dt`` exceeds ``limit`` (the message names ``--dt`` and
        ``--duration``), or is not a finite number.
    """
    n = duration / dt
    if not math.isfinite(n) or n > limit:
        raise ValueError(
            f"duration {duration:g} s / dt {dt:g} s = {n:.3g} steps exceeds the limit of "
            f"{limit:.0e} steps (~{RUN_BYTES_PER_STEP} B each, {MAX_RUN_BYTES / 2**30:g} GiB "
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


@dataclass(frozen=True)
class SimulationResult:
    """One closed-loop run.

    Attributes
    ----------
    t : numpy.ndarray, shape (N+1,)
        Sample times [s] (read-only: shared by the runs on one grid, see :func:`time_grid`).
    x : numpy.ndarray, shape (N+1, 4)
        Plant state ``(w [m/s], q [rad/s], theta [rad], z [m])``.
    delta : numpy.ndarray, shape (N+1,)
        Saturated stern-plane angle [rad], the law's output at ``(t_k, x_k)``.
    z_ref : numpy.ndarray, shape (N+1,)
        Depth command [m] (read-only for the fixed-step backends, like ``t``).
    theta_d : numpy.ndarray, shape (N+1,)
        Desired pitch theta_D of the guidance [rad] (Eq. 15).
    U : numpy.ndarray, shape (N+1,)
        Surge speed U(t) [m/s] at each sample.
    xc : numpy.ndarray, shape (N+1, n)
        Controller states (n = 0 for the H-inf controller).
    backend : str
        Backend actually used ("c", "rk4" or "cvodes").
    scenario : Scenario
    controller : str
        Controller name.
    gain : numpy.ndarray or None
        The H-inf gain K (None for other controllers).
    dt : float
        Step (fixed-step backends) or output sampling interval (cvodes) [s].
    labels : tuple of str
        Labels with units of ``t, w, q, theta, z, delta, z_ref, theta_d, U``.
    delta_cmd : numpy.ndarray or None
        The law's stern command [rad] when an actuator is in the loop (then ``delta`` is
        the fin angle); None for the ideal stern plane.
    """

    t: np.ndarray
    x: np.ndarray
    delta: np.ndarray
    z_ref: np.ndarray
    theta_d: np.ndarray
    U: np.ndarray
    xc: np.ndarray
    backend: str
    scenario: Scenario
    controller: str
    gain: np.ndarray | None
    dt: float
    labels: tuple[str, ...] = field(
        default=(
            "t [s]", *STATE_LABELS, "delta [rad]", "z_ref [m]", "theta_d [rad]", "U [m/s]"
        )
    )  # fmt: skip
    delta_cmd: np.ndarray | None = None

    @property
    def w(self) -> np.ndarray:
        """Heave velocity w [m/s]."""
        return self.x[:, 0]

    @property
    def q(self) -> np.ndarray:
        """Pitch rate q [rad/s]."""
        return self.x[:, 1]

    @property
    def theta(self) -> np.ndarray:
        """Pitch angle theta [rad]."""
        return self.x[:, 2]

    @property
    def z(self) -> np.ndarray:
        """Depth z [m, positive down]."""
        return self.x[:, 3]

    def to_csv(self, path: str | Path) -> Path:
        """Write ``t,w,q,theta,z,delta,z_ref,theta_d,U`` (SI units, header line) atomically."""
        data = np.column_stack([self.t, self.x, self.delta, self.z_ref, self.theta_d, self.U])
        lines = ["t,w,q,theta,z,delta,z_ref,theta_d,U"]
        lines += [",".join(f"{v:.17g}" for v in row) for row in data]
        return atomic_write_text(path, "\n".join(lines) + "\n")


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


def _check_finite(t: np.ndarray, X: np.ndarray, delta: np.ndarray) -> None:
    # one pass: NaN and inf both fail the comparison
    bad = ~(np.abs(X) < DIVERGED_LIMIT).all(axis=1) | ~np.isfinite(delta)
    if np.any(bad):
        raise divergence_error(float(t[int(np.argmax(bad))]))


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


#: Steps per ``mapaccum`` Function of the rk4 backend.  Building a mapaccum of n steps
#: costs ~1.3 s at n = 60 000 but ~0.05 s up to a few thousand, so a mission runs as
#: chunks of this size (memoised per graph and size; the same step Function, so the result
#: is the same as one mapaccum).
RK4_CHUNK = 4096

_MAPACCUMS: Memo[ca.Function] = Memo("rk4 mapaccum chunks", maxsize=32)


def _run_rk4(
    cl: ClosedLoop, grid: TimeGrid, Us: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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


def _run_c(
    cl: ClosedLoop, grid: TimeGrid, Us: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    lib = c_backend.compiled_mission(cl.key, cl.step, cl.output, DIVERGED_LIMIT, cl.signals)
    X, delta, theta_d, bad = lib.run(
        cl.X0, grid.t[:-1], grid.dt, grid.z_step, Us, float(grid.t[-1]),
        float(grid.z_ref[-1]), cl.pc, cl.pp,
    )  # fmt: skip
    if bad >= 0:
        raise divergence_error(float(grid.t[bad]))
    return X, delta, theta_d


def _run_cvodes(
    cl: ClosedLoop, t: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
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


def simulate(
    scenario: Scenario,
    controller: Controller | None = None,
    backend: Backend = "c",
    dt: float = DEFAULT_DT,
    duration: float | None = None,
    speed: SpeedProfile | None = None,
    actuator: Actuator | None = None,
) -> SimulationResult:
    """Simulate the closed loop of a scenario.

    Parameters
    ----------
    scenario : Scenario
        The run (:func:`auvcas.scenario`).
    controller : Controller, optional
        Default: :class:`~auvcas.control.hinf.HinfController` with the scenario's gain.
    backend : {"c", "rk4", "cvodes"}
        ``"c"``: generated C (falls back to ``"rk4"`` with a warning when no compiler is
        found or the library cannot be built); ``"rk4"``: CasADi RK4 step, ``mapaccum``;
        ``"cvodes"``: CVODES, rtol 1e-10, one integration per depth-command segment and
        speed-profile piece, sampled every ``dt``.
    dt : float
        Step (output interval for cvodes) [s], ``0 < dt <= duration``.
    duration : float, optional
        Mission length [s], > 0; default ``scenario.duration``.
    speed : SpeedProfile, optional
        Surge speed ``U(t)``; default ``scenario.profile`` (constant ``scenario.surge``
        unless the scenario has a profile).  The gain stays the scenario's.
    actuator : Actuator, optional
        Stern-plane servo and fault (:mod:`auvcas.model.actuator`); then ``delta`` of the result
        is the fin angle state and ``delta_cmd`` the law's command.  Default: the ideal
        (instantaneous) stern plane, exactly as without this argument.  For the sampled
        loop, sensors and scenarios see :func:`auvcas.sim.sampled.simulate_realistic`.

    Returns
    -------
    SimulationResult

    Raises
    ------
    ValueError
        Bad ``dt``, ``duration`` (or more than :data:`MAX_STEPS` steps), backend or
        scenario.
    auvcas.SimulationError
        The run diverged (the message gives the time) or the integrator failed.

    Examples
    --------
    >>> import auvcas
    >>> sc = auvcas.scenario("perturbed", gain=auvcas.core.paper.paper_gain("perturbed"))
    >>> res = auvcas.simulate(sc, backend="rk4", duration=1.0)
    >>> res.x.shape
    (101, 4)
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; valid backends: {', '.join(BACKENDS)}")
    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario must be an auvcas.Scenario, got {type(scenario).__name__}")
    if speed is not None:
        scenario = dataclasses.replace(scenario, speed=speed)
    duration = scenario.duration if duration is None else positive_float("duration", duration)
    dt = positive_float("dt", dt)
    if dt > duration:
        raise ValueError(f"dt must be <= duration ({duration:g} s), got {dt!r}")
    check_steps(dt, duration)
    cl = build_closed_loop(scenario, controller, actuator)
    grid = time_grid(scenario, dt, duration)
    used = backend
    if backend == "c" and codegen.find_compiler() is None:
        warn_c_fallback("no C compiler found (gcc/cc, or CC)")
        used = "rk4"
    U_rec = None
    if used in ("c", "rk4"):
        Us = speed_samples(scenario.profile, dt, duration)
        if used == "c":
            try:
                X, delta, theta_d = _run_c(cl, grid, Us)  # checks divergence step by step
            except CodegenError as exc:
                warn_c_fallback(str(exc))
                used = "rk4"
        if used == "rk4":
            X, delta, theta_d = _run_rk4(cl, grid, Us)
            _check_finite(grid.t, X, delta)
        z_ref = grid.z_ref
        U_rec = Us[0::2]
    else:
        X, delta, theta_d, z_ref, U_rec = _run_cvodes(cl, grid.t, dt)
        _check_finite(grid.t, X, delta)
    gain = getattr(cl.controller, "K", None)
    delta_cmd = None
    if actuator is not None:  # the fin angle is the last state; the law's output is the command
        delta_cmd, delta, X = delta, X[:, -1].copy(), X[:, :-1]
    # without controller states X is x: no copy (a 600-s copy is ~2 MB of fresh pages)
    x, xc = (X, X[:, 4:]) if X.shape[1] == 4 else (X[:, :4].copy(), X[:, 4:].copy())
    return SimulationResult(
        t=grid.t,
        x=x,
        delta=delta,
        z_ref=z_ref,
        theta_d=theta_d,
        U=U_rec,
        xc=xc,
        backend=used,
        scenario=scenario,
        controller=cl.controller.name,
        gain=None if gain is None else np.asarray(gain, dtype=float),
        dt=dt,
        delta_cmd=delta_cmd,
    )


def warn_c_fallback(reason: str, stacklevel: int = 3) -> None:
    """The ``RuntimeWarning`` of a ``"c"`` run that falls back to ``"rk4"`` (``reason``)."""
    warnings.warn(
        f"C backend unavailable ({reason}); falling back to the rk4 backend",
        RuntimeWarning,
        stacklevel=stacklevel,
    )
