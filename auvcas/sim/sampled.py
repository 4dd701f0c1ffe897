"""Sampled-data control with a zero-order hold, sensor noise, and the realism presets.

The paper's controller is evaluated at every integrator instant on the true state.  Here
the controller runs at ``f_s`` Hz: at each sample instant ``t_k = k h``
(``h = 1 / f_s``) it reads the measurement ``y_k = x(t_k) + b + sigma n_k`` (bias ``b``,
white noise ``n_k`` from a seeded generator, :class:`Sensors`), the depth command and the
surge speed at ``t_k``, and returns a command held (ZOH) until ``t_(k+1)``; the plant,
optionally with the stern servo (:mod:`auvcas.model.actuator`), integrates between samples on
the ``dt`` grid on any backend (:mod:`auvcas.sim.sampled_plant`: RK4 steps of ``dt`` in CasADi
or in generated C, or CVODES).  ``h`` must be a whole multiple of ``dt``.

Controller states (FOFTSMC's Oustaloup filters and command filter, PID's integrator) are
advanced over each period with the sampled inputs held, by ``ceil(h / CONTROLLER_SUBSTEP)``
classical RK4 sub-steps: for the linear filters this is their ZOH-equivalent (exact)
discretisation up to RK4 truncation (relative ~ (lambda h_s)^5 / 120 per sub-step), and the
sub-step keeps ``|lambda| h_s`` inside RK4's stability region for FOFTSMC's fastest pole
(~53 rad/s) at any control rate.  The sub-step does not depend on the plant's ``dt``.

:func:`simulate_realistic` runs a :class:`Realism` (control rate, actuator, sensors) on a
scenario; :data:`REALISM_PRESETS` names the documented variants used by the CLI and the
extended study.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from auvcas.control.base import Controller
from auvcas.core._deprecate import deprecated_getattr
from auvcas.core._memo import Memo
from auvcas.core._validate import positive_float
from auvcas.core.names import CONTROL_RATE_RANGE_HZ, DEFAULT_DT, BackendName
from auvcas.estimation.sensors import DEFAULT_SIGMA, SIGMA_SOURCES, SigmaSource
from auvcas.model.actuator import Actuator, Fault, parse_fault
from auvcas.sim.backends import DEFAULT_BACKEND, Backend
from auvcas.sim.backends import backend as backend_named
from auvcas.sim.closed_loop import (
    ClosedLoop,
    PreparedRun,
    build_closed_loop,
    divergence_error,
    prepare_run,
)
from auvcas.sim.scenarios import Scenario
from auvcas.sim.simulation import SimulationResult, simulate

__all__ = [
    "CONTROLLER_SUBSTEP",
    "DEFAULT_SIGMA",
    "REALISM_PRESETS",
    "Realism",
    "SampledResult",
    "SIGMA_SOURCES",
    "Sensors",
    "SigmaSource",
    "override_realism",
    "python_sampler",
    "realism_from_mapping",
    "realism_preset",
    "reference_vectors",
    "simulate_realistic",
]

#: Largest RK4 sub-step of the controller states within one control period [s].
CONTROLLER_SUBSTEP = 0.01


@dataclass(frozen=True, kw_only=True)
class Sensors:
    """Measurement noise and bias of ``(w, q, theta, z)``, seeded.

    Parameters
    ----------
    sigma : 4 floats
        White-noise standard deviations ``(m/s, rad/s, rad, m)``, >= 0 (default
        :data:`DEFAULT_SIGMA`).
    bias : 4 floats
        Constant biases, same units (default 0).
    seed : int
        Seed of :class:`numpy.random.SeedSequence` (one per run; a campaign spawns them).
    """

    sigma: tuple[float, float, float, float] = DEFAULT_SIGMA
    bias: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("sigma", "bias"):
            v = np.asarray(getattr(self, name), dtype=float).ravel()
            if v.size != 4 or not np.all(np.isfinite(v)):
                raise ValueError(
                    f"sensor {name} must be 4 finite numbers, got {getattr(self, name)!r}"
                )
            object.__setattr__(self, name, tuple(float(a) for a in v))
        if min(self.sigma) < 0:
            raise ValueError(f"sensor sigma must be >= 0, got {self.sigma!r}")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"sensor seed must be an integer >= 0, got {self.seed!r}")

    def describe(self) -> list[str]:
        """One line per channel: the sigma used and, for a default value, its source."""
        lines = []
        for s, src in zip(self.sigma, SIGMA_SOURCES, strict=True):
            line = f"{src.channel}: sigma = {s:.3g}"
            if s == src.sigma:
                line += f" (source: {src.source}; {src.derivation})"
            else:
                line += " (set by the caller, not the default)"
            lines.append(line)
        return lines

    def table(self, n: int) -> np.ndarray:
        """Measurement errors at ``n`` sample instants, ``(n, 4)``: ``bias + sigma N(0, 1)``."""
        rng = np.random.default_rng(np.random.SeedSequence(self.seed))
        return np.asarray(self.bias) + rng.standard_normal((n, 4)) * np.asarray(self.sigma)


@dataclass(frozen=True, kw_only=True)
class Realism:
    """What of the vehicle's reality a run includes (all optional: default = the ideal loop).

    Parameters
    ----------
    control_rate : float, optional
        Controller rate f_s [Hz]; None: the continuous loop (law at every integrator
        evaluation).
    actuator : Actuator, optional
        Stern servo and fault.
    sensors : Sensors, optional
        Measurement noise (needs ``control_rate``).
    """

    control_rate: float | None = None
    actuator: Actuator | None = None
    sensors: Sensors | None = None

    def __post_init__(self) -> None:
        if self.control_rate is not None:
            rate = positive_float("control rate", self.control_rate)
            lo, hi = CONTROL_RATE_RANGE_HZ
            if not lo <= rate <= hi:
                raise ValueError(f"control rate must be in [{lo:g}, {hi:g}] Hz, got {rate:g}")
            object.__setattr__(self, "control_rate", rate)
        if self.sensors is not None and self.control_rate is None:
            raise ValueError(
                "sensor noise needs a control rate (it is sampled at control instants)"
            )

    def describe(self) -> str:
        """One line naming the parts and their numbers."""
        parts = []
        if self.control_rate is not None:
            parts.append(f"control at {self.control_rate:g} Hz (ZOH)")
        a = self.actuator
        if a is not None:
            parts.append(f"servo tau = {a.tau:g} s, rate limit {a.rate_limit:g} rad/s")
            if a.fault is not None:
                parts.append(
                    f"fault {a.fault.kind} at {a.fault.time:g} s (value {a.fault.value:g})"
                )
        if self.sensors is not None:
            parts.append(
                "noise sigma (w, q, theta, z) = " + ", ".join(f"{s:g}" for s in self.sensors.sigma)
            )
        return "; ".join(parts) or "ideal loop"


#: Default control rate of the realism presets [Hz] (a typical AUV autopilot, 10-50 Hz).
PRESET_RATE = 10.0
#: Fault time of the fault presets [s]: during the 2 -> 8 m step (starts at 200 s).
PRESET_FAULT_TIME = 210.0


def _servo(fault: Fault | None = None) -> Actuator:
    return Actuator(fault=fault)


#: Named realism presets (docs/sensor-noise.md).  All run at :data:`PRESET_RATE` Hz with the default
#: servo; ``noisy`` adds :data:`DEFAULT_SIGMA` noise (seed 0); the fault presets start
#: their fault at :data:`PRESET_FAULT_TIME` s: ``fault-loe`` keeps 50 % of the fin lift,
#: ``fault-stuck`` holds the fin, ``fault-hardover`` drives it to the + limit.
REALISM_PRESETS: dict[str, Realism] = {
    "sampled": Realism(control_rate=PRESET_RATE, actuator=_servo()),
    "noisy": Realism(control_rate=PRESET_RATE, actuator=_servo(), sensors=Sensors()),
    "fault-loe": Realism(
        control_rate=PRESET_RATE,
        actuator=_servo(Fault(kind="loe", time=PRESET_FAULT_TIME, value=0.5)),
    ),
    "fault-stuck": Realism(
        control_rate=PRESET_RATE, actuator=_servo(Fault(kind="stuck", time=PRESET_FAULT_TIME))
    ),
    "fault-hardover": Realism(
        control_rate=PRESET_RATE,
        actuator=_servo(Fault(kind="hardover", time=PRESET_FAULT_TIME, value=1.0)),
    ),
}


def realism_preset(name: str) -> Realism:
    """The named :class:`Realism` (:data:`REALISM_PRESETS`); ValueError naming the valid ones."""
    if name not in REALISM_PRESETS:
        raise ValueError(f"unknown realism preset {name!r}; valid: {', '.join(REALISM_PRESETS)}")
    return REALISM_PRESETS[name]


@dataclass(frozen=True)
class SampledResult(SimulationResult):
    """A sampled-data run: a :class:`~auvcas.sim.simulation.SimulationResult` plus its samples.

    Attributes
    ----------
    control_rate : float
        f_s [Hz].
    t_sample : numpy.ndarray, shape (K,)
        Sample instants [s].
    y_sample : numpy.ndarray, shape (K, 4)
        Measurements ``(w, q, theta, z)`` the controller read.
    u_sample : numpy.ndarray, shape (K,)
        Commands it returned [rad].
    """

    control_rate: float = 0.0
    t_sample: np.ndarray = field(default_factory=lambda: np.zeros(0))
    y_sample: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    u_sample: np.ndarray = field(default_factory=lambda: np.zeros(0))


@dataclass(frozen=True)
class _SampledGraph:
    ctrl_substep: ca.Function
    law: ca.Function


_SAMPLED: Memo[_SampledGraph] = Memo("sampled-data graphs", maxsize=16)
_MAPS: Memo[ca.Function] = Memo("sampled-data maps", maxsize=64)


def _build_sampled(law: ca.Function, n_c: int) -> _SampledGraph:
    # controller states: RK4 sub-step with the sample (y, z_ref, U) held
    t = ca.SX.sym("t")
    xc = ca.SX.sym("xc", n_c)
    y, z_ref, Uk = ca.SX.sym("y", 4), ca.SX.sym("z_ref"), ca.SX.sym("Uk")
    pc = ca.SX.sym("pc", law.size1_in(5))
    hs = ca.SX.sym("hs")

    def g(tt, xx):
        return law(tt, y, xx, z_ref, Uk, pc)[1]

    j1 = g(t, xc)
    j2 = g(t + hs / 2, xc + hs / 2 * j1)
    j3 = g(t + hs / 2, xc + hs / 2 * j2)
    j4 = g(t + hs, xc + hs * j3)
    ctrl_substep = ca.Function(
        "ctrl_substep", [xc, t, hs, y, z_ref, Uk, pc], [xc + hs / 6 * (j1 + 2 * j2 + 2 * j3 + j4)],
        ["xc", "t", "hs", "y", "z_ref", "U", "pc"], ["xc_next"],
    )  # fmt: skip
    return _SampledGraph(ctrl_substep=ctrl_substep, law=law)


class PythonSampler:
    """The sampled-data controller of a closed loop, in Python (CasADi): the reference.

    ``sample(t, y, z_ref, U) -> (u, theta_d)`` returns the command at a sample instant and
    advances the controller states over the period ``h`` (see the module docstring).
    """

    def __init__(self, cl: ClosedLoop, graph: _SampledGraph, h: float) -> None:
        self._law, self._pc, self._h = graph.law, cl.pc, h
        self._n_c = int(cl.controller.n_states())
        self.xc = np.asarray(cl.X0[4 : 4 + self._n_c], dtype=float).copy()
        n_sub = max(1, math.ceil(h / CONTROLLER_SUBSTEP - 1e-9))
        self._hs = h / n_sub
        self._n_sub = n_sub
        key = ("ctrl", graph.law.name(), self._n_c, n_sub)
        self._fold = _MAPS.get(key, lambda: graph.ctrl_substep.mapaccum("ctrl_period", n_sub))

    def sample(
        self, t: float, y: np.ndarray, z_ref: float, U: float, pc: np.ndarray | None = None
    ) -> tuple[float, float]:
        """Command [rad] and theta_D [rad] at sample time ``t`` [s]; advances the states.

        ``pc`` replaces the run's parameter vector for this sample (an estimator's
        offset-free target, :mod:`auvcas.sim.estimated`).
        """
        pc = self._pc if pc is None else pc
        u, _, th = self._law(t, y, self.xc, z_ref, U, pc)
        if self._n_c:
            ts = (t + self._hs * np.arange(self._n_sub)).reshape(1, -1)
            xs = self._fold(self.xc, ts, self._hs, y, z_ref, U, pc)
            self.xc = np.asarray(xs)[:, -1].copy()
        return float(u), float(th)


def python_sampler(cl: ClosedLoop, h: float) -> PythonSampler:
    """The :class:`PythonSampler` of ``cl`` at period ``h`` [s] (its graph memoised)."""
    law, n_c = cl.controller.law(), int(cl.controller.n_states())
    return PythonSampler(cl, _SAMPLED.get((law.name(), n_c), lambda: _build_sampled(law, n_c)), h)


def simulate_realistic(
    scenario: Scenario,
    controller: Controller | None = None,
    realism: Realism | None = None,
    backend: str | Backend = DEFAULT_BACKEND,
    dt: float = DEFAULT_DT,
    duration: float | None = None,
    sampler: Any = None,
) -> SimulationResult:
    """Simulate a scenario with the parts of reality in ``realism``.

    Parameters
    ----------
    scenario, controller, dt, duration
        As :func:`auvcas.sim.simulation.simulate`.
    realism : Realism, optional
        Default: the ideal loop (exactly :func:`~auvcas.sim.simulation.simulate`).
    backend : {"c", "rk4", "cvodes"}
        Integrator of the plant (:mod:`auvcas.sim.backends`).  The continuous loop (no
        control rate) is :func:`~auvcas.sim.simulation.simulate`'s.  The sampled loop
        integrates the plant between samples (:mod:`auvcas.sim.sampled_plant`): ``"c"``
        (default) RK4 steps of ``dt`` as generated C, one call per control period (falls
        back to ``"rk4"`` with a ``RuntimeWarning`` when no C compiler is found or the
        library cannot be built); ``"rk4"`` the same steps as a CasADi ``mapaccum``;
        ``"cvodes"`` CVODES (rtol 1e-10) restarted
        at each sample, speed knot and fault time, sampled every ``dt``.  The controller
        (``sampler``) runs in Python between periods on every backend.  The result's
        ``backend`` is the one actually used.
    sampler : object, optional
        The sampled-data controller, an object with ``sample(t, y, z_ref, U) -> (u,
        theta_d)``; default :class:`PythonSampler` of ``controller``.  The compiled C
        controller (:mod:`auvcas.export.embedded`) is passed here for software-in-the-loop.

    Returns
    -------
    SimulationResult, or SampledResult for the sampled loop.

    Raises
    ------
    ValueError
        Bad arguments, or a control period that is not a whole multiple of ``dt``.
    auvcas.SimulationError
        The run diverged (:class:`~auvcas.sim.simulation.DivergenceError`, with the first time
        a state reached the divergence limit) or CVODES failed.
    """
    realism = Realism() if realism is None else realism
    if realism.control_rate is None:
        if sampler is not None:
            raise ValueError("a sampled controller needs a control rate")
        return simulate(scenario, controller, backend=backend, dt=dt, duration=duration,
                        actuator=realism.actuator)  # fmt: skip
    be = backend_named(backend)
    run = prepare_run(scenario, controller, dt=dt, duration=duration,
                      actuator=realism.actuator, control_rate=realism.control_rate)  # fmt: skip
    return _run_sampled(run, be, realism, sampler)


def _run_sampled(run: PreparedRun, be: Backend, realism: Realism, sampler: Any) -> SampledResult:
    act, cl, grid, Us, m = run.loop.actuator, run.loop, run.grid, run.speeds, run.control_steps
    n_c = int(cl.controller.n_states())
    law = cl.controller.law()
    graph = _SAMPLED.get((law.name(), n_c), lambda: _build_sampled(law, n_c))
    h = m * run.dt
    n = grid.n_steps
    plant = be.periods(run)
    n_samples = math.ceil(n / m) + (1 if n % m == 0 else 0)  # a sample at t_N if on the grid
    noise = (
        np.zeros((n_samples, 4)) if realism.sensors is None else realism.sensors.table(n_samples)
    )
    if sampler is None:
        sampler = PythonSampler(cl, graph, h)
    Xp = np.empty((n + 1, 4 + int(act is not None)))
    Xp[0] = np.concatenate([cl.X0[:4], cl.X0[4 + n_c :]])
    u_rec = np.empty(n + 1)
    th_rec = np.empty(n + 1)
    t_s, y_s, u_s = np.empty(n_samples), np.empty((n_samples, 4)), np.empty(n_samples)
    for k in range(n_samples):
        j0 = k * m
        y = Xp[j0, :4] + noise[k]
        u, th = sampler.sample(float(grid.t[j0]), y, float(grid.z_ref[j0]), float(Us[2 * j0]))
        t_s[k], y_s[k], u_s[k] = grid.t[j0], y, u
        j1 = min(j0 + m, n)
        u_rec[j0 : j1 + 1] = u
        th_rec[j0 : j1 + 1] = th
        if j1 == j0:
            break
        if not math.isfinite(u):
            raise divergence_error(float(grid.t[j0]))
        plant.advance(Xp, j0, j1, u)
    x = Xp[:, :4].copy()
    delta, delta_cmd = (u_rec, None) if act is None else (Xp[:, 4].copy(), u_rec)
    gain = getattr(cl.controller, "K", None)
    return SampledResult(
        t=grid.t, x=x, delta=delta, z_ref=grid.z_ref, theta_d=th_rec, U=Us[0::2],
        xc=np.zeros((n + 1, 0)), backend=plant.backend, scenario=run.scenario,
        controller=cl.controller.name, gain=None if gain is None else np.asarray(gain, dtype=float),
        dt=run.dt,
        delta_cmd=delta_cmd, control_rate=float(realism.control_rate), t_sample=t_s[: k + 1],
        y_sample=y_s[: k + 1], u_sample=u_s[: k + 1],
    )  # fmt: skip


def override_realism(
    base: Realism,
    *,
    control_rate: float | None = None,
    tau: float | None = None,
    rate_limit: float | None = None,
    fault: Fault | None = None,
    noise: bool = False,
    seed: int | None = None,
) -> Realism:
    """``base`` with the given parts replaced (None/False: keep ``base``'s).

    A servo parameter or a fault adds the default servo when ``base`` has none; ``noise``
    or ``seed`` adds the default sensors.
    """
    act = base.actuator
    if tau is not None or rate_limit is not None or fault is not None:
        changes: dict[str, Any] = {}
        if tau is not None:
            changes["tau"] = tau
        if rate_limit is not None:
            changes["rate_limit"] = rate_limit
        if fault is not None:
            changes["fault"] = fault
        act = dataclasses.replace(act or Actuator(), **changes)
    sensors = base.sensors
    if noise or seed is not None:
        sensors = dataclasses.replace(sensors or Sensors(), seed=seed or 0)
    rate = base.control_rate if control_rate is None else control_rate
    return Realism(control_rate=rate, actuator=act, sensors=sensors)


#: Keys of a mission file's ``[realism]`` table, with units.
REALISM_FIELDS: dict[str, str] = {
    "scenario": "named variant (sampled, noisy, fault-loe, fault-stuck, fault-hardover)",
    "control_rate": "Hz, sampled-data control with ZOH",
    "actuator_tau": "s, servo time constant",
    "rate_limit": "rad/s, servo rate limit",
    "fault": "'KIND:T[:VALUE]' stern fault",
    "noise": "true: sensor noise with the default sigmas",
    "seed": "noise seed (integer >= 0)",
}


def realism_from_mapping(items: Any, *, filename: str = "<mapping>") -> Realism:
    """The :class:`Realism` of a mission file's ``[realism]`` table (key/value pairs).

    Raises
    ------
    ValueError
        One line ``"<file>: realism.<key>: <what is wrong>"``.
    """

    table = dict(items)
    kw: dict[str, Any] = {}
    for key, value in table.items():
        where = f"{filename}: realism.{key}"
        if key not in REALISM_FIELDS:
            raise ValueError(
                f"{filename}: unknown field realism.{key!r}; fields: {list(REALISM_FIELDS)}"
            )
        try:
            if key in ("scenario", "fault"):
                if not isinstance(value, str):
                    raise ValueError(f"must be a string, got {value!r}")
                kw[key] = value if key == "scenario" else parse_fault(value)
            elif key == "noise":
                if not isinstance(value, bool):
                    raise ValueError(f"must be true or false, got {value!r}")
                kw[key] = value
            elif key == "seed":
                if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                    raise ValueError(f"must be an integer >= 0, got {value!r}")
                kw[key] = value
            else:
                if isinstance(value, bool) or not isinstance(value, int | float):
                    raise ValueError(f"must be a number, got {value!r}")
                kw[key] = positive_float(key, value)
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None
    try:
        base = realism_preset(kw.pop("scenario")) if "scenario" in kw else Realism()
        return override_realism(
            base, control_rate=kw.get("control_rate"), tau=kw.get("actuator_tau"),
            rate_limit=kw.get("rate_limit"), fault=kw.get("fault"),
            noise=kw.get("noise", False), seed=kw.get("seed"),
        )  # fmt: skip
    except ValueError as exc:
        raise ValueError(f"{filename}: realism: {exc}") from None


def reference_vectors(
    sc: Scenario,
    controller: Controller,
    rate_hz: float,
    n_random: int = 200,
    seed: int = 0,
    speeds: Any = None,
) -> np.ndarray:
    """Test vectors of a sampled-data controller: rows ``w, q, theta, z, z_ref, U, delta_cmd``.

    The samples of a 600-s noisy mission at ``rate_hz`` (no servo, sensors seed ``seed``;
    plant step ``dt = h / ceil(h / 0.01 s)``; the speed is ``sc``'s profile),
    then ``n_random`` random measurements (w in +-1 m/s, q in +-0.5 rad/s, theta in +-0.5
    rad, z and z_ref in [0, 10] m, U in [0.5, 3] m/s; many saturate).  Each command is the
    Python sampled-data controller's; for a static law the rows are independent.

    Parameters
    ----------
    speeds : sequence of float, optional
        Surge speeds [m/s] that must appear (e.g. a gain schedule's grid and ends): the
        random U is then drawn in ``[min(speeds), max(speeds)]``, and each speed gets 4
        rows of its own (random w, q, theta, z, z_ref).
    """
    realism = Realism(control_rate=rate_hz, sensors=Sensors(seed=seed))
    h = 1.0 / positive_float("control rate", rate_hz)
    res = simulate_realistic(sc, controller, realism, backend=BackendName.RK4,
                             dt=h / max(1, math.ceil(h / DEFAULT_DT - 1e-9)))  # fmt: skip
    k = np.round(res.t_sample / res.dt).astype(int)
    rows = [np.column_stack([res.y_sample, res.z_ref[k], res.U[k], res.u_sample])]
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    lo = np.array([-1.0, -0.5, -0.5, 0.0, 0.0, 0.5])
    hi = np.array([1.0, 0.5, 0.5, 10.0, 10.0, 3.0])
    if speeds is not None:
        speeds = np.asarray(speeds, dtype=float).ravel()
        lo[5], hi[5] = speeds.min(), speeds.max()
    X = lo + (hi - lo) * rng.random((n_random, 6))
    if speeds is not None:
        Xs = lo + (hi - lo) * rng.random((4 * speeds.size, 6))
        Xs[:, 5] = np.repeat(speeds, 4)
        X = np.vstack([X, Xs])
    cl = build_closed_loop(sc, controller)
    graph = _SAMPLED.get(
        (cl.controller.law().name(), int(cl.controller.n_states())),
        lambda: _build_sampled(cl.controller.law(), int(cl.controller.n_states())),
    )
    sampler = PythonSampler(cl, graph, 1.0 / rate_hz)
    u = [sampler.sample(0.0, r[:4], r[4], r[5])[0] for r in X]
    rows.append(np.column_stack([X, u]))
    return np.vstack(rows)


#: Renamed for one word per concept; the old names warn for one release.
__getattr__ = deprecated_getattr(
    __name__,
    {
        "REALISM_SCENARIOS": ("auvcas.sim.sampled", "REALISM_PRESETS"),
        "realism_scenario": ("auvcas.sim.sampled", "realism_preset"),
        "SCENARIO_RATE": ("auvcas.sim.sampled", "PRESET_RATE"),
        "SCENARIO_FAULT_TIME": ("auvcas.sim.sampled", "PRESET_FAULT_TIME"),
    },
)
