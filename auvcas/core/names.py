"""Names and defaults shared by the library, the CLI, the report and the scripts.

Import-light on purpose (standard library only): the CLI reads its choices and defaults
from here before anything heavy is imported.  Every prose sentence that states a default
is rendered from these objects, never from a copied literal.

Vocabulary (one word per concept, used in every library signature):

``case``
    A scenario's *name*, one of :class:`ScenarioName` (the paper's Cases 1-3), e.g.
    ``design(case, plant)``, ``design_schedule(case, surges)``.
``scenario``
    A :class:`auvcas.sim.scenarios.Scenario` *object*: one fully described run.
``surge``
    A design speed: the scalar surge speed [m/s] a plant is linearised at or a gain is
    designed for (``Scenario.surge``, ``linearize(surge=...)``, CLI ``--surge``); a grid
    of them is ``surges``.  :attr:`auvcas.model.vehicle.Vehicle.nominal_speed` is the
    vehicle's default ``surge``.
``speed``
    The run's surge speed profile ``U(t)``, an :class:`auvcas.model.speed.SpeedProfile`
    (``Scenario.speed``, ``simulate(speed=...)``, CLI ``--speed``).  ``Scenario.profile``
    is that profile resolved (a constant ``surge`` when ``speed`` is None).
``U``
    The paper's symbol for the instantaneous surge speed value ``U(t)`` [m/s], used only
    inside the equations: control laws, right-hand sides and the C ABI.
``schedule``
    A gain table ``K(U)`` over design speeds (:mod:`auvcas.design.schedule`).  The depth
    command is a :class:`~auvcas.sim.scenarios.DepthCommand` (``Scenario.depth_steps``).
``sampled``
    Sampled-data (zero-order-hold) control only (:mod:`auvcas.sim.sampled`).  Random
    Monte Carlo values are *draws* (:mod:`auvcas.campaign.draws`).
``preset``
    A named, documented configuration: vehicle presets and realism presets
    (:data:`auvcas.sim.sampled.REALISM_PRESETS`).
"""

from __future__ import annotations

from enum import StrEnum

__all__ = [
    "BACKEND_NAMES",
    "CAMPAIGN_CONTROLLERS",
    "MAX_RUNS",
    "MAX_WORKERS",
    "MAX_SCHEDULE_POINTS",
    "ESTIMATOR_NAMES",
    "DEFAULT_BACKEND",
    "DEFAULT_DT",
    "DEFAULT_K_Z",
    "DEFAULT_SURGE",
    "DEFAULT_THETA_I",
    "MISSION_DURATION",
    "REALISM_PRESET_NAMES",
    "SCENARIO_NAMES",
    "BackendName",
    "ControllerName",
    "RunStatus",
    "ScenarioName",
]


class ScenarioName(StrEnum):
    """The paper's three cases (Section 5)."""

    NOMINAL = "nominal"
    PERTURBED = "perturbed"
    UNCERTAIN = "uncertain"


class BackendName(StrEnum):
    """Simulation backends: generated C, CasADi RK4, CVODES reference.

    The names of the backend registry ``auvcas.sim.backends.BACKENDS``, in its order.
    """

    C = "c"
    RK4 = "rk4"
    CVODES = "cvodes"


class ControllerName(StrEnum):
    """Depth controllers by name."""

    HINF = "hinf"
    FOFTSMC = "foftsmc"
    PID = "pid"
    LQR = "lqr"
    OPEN_LOOP = "open-loop"
    HINF_SCHEDULED = "hinf-scheduled"


#: Controllers a Monte Carlo campaign runs (``auvcas.campaign.montecarlo``).
CAMPAIGN_CONTROLLERS: tuple[str, ...] = (
    str(ControllerName.HINF),
    str(ControllerName.FOFTSMC),
    str(ControllerName.LQR),
)

#: Most runs of one campaign: its draws and results are held in memory (~2 kB per run
#: plus the depth envelope).
MAX_RUNS = 10_000_000

#: Most threads or LocalCluster worker processes of a campaign.
MAX_WORKERS = 1024

#: State estimators of the sampled-data loop (``auvcas.estimation``): none reads the
#: (noisy) state, kf a Kalman filter, ekf an extended Kalman filter on the CasADi model.
ESTIMATOR_NAMES: tuple[str, ...] = ("none", "kf", "ekf")

#: Largest grid of a gain schedule (the capacity of the runtime table, ``hinf_sched_64``).
MAX_SCHEDULE_POINTS = 64


class RunStatus(StrEnum):
    """How a mission ended (``auvcas.sim.metrics.run_status``)."""

    SETTLED = "settled"
    NOT_SETTLED = "not settled"
    LIMIT_CYCLE = "limit cycle"
    UNBOUNDED = "unbounded"
    DIVERGED = "diverged"


#: The paper's scenario names, in its order (Cases 1-3).
SCENARIO_NAMES: tuple[str, ...] = tuple(m.value for m in ScenarioName)
#: Valid simulation backend names (default first).
BACKEND_NAMES: tuple[str, ...] = tuple(m.value for m in BackendName)
#: Names of the realism presets (:data:`auvcas.sim.sampled.REALISM_PRESETS`), CLI order.
REALISM_PRESET_NAMES: tuple[str, ...] = (
    "sampled", "noisy", "fault-loe", "fault-stuck", "fault-hardover",
)  # fmt: skip

#: Backend of ``simulate`` and ``simulate_realistic`` (and the CLI) when none is named.
DEFAULT_BACKEND = BackendName.C
#: Integration step of the fixed-step backends [s].
DEFAULT_DT = 0.01
#: Maximum approach angle theta_I of the guidance [rad] (not printed in the paper).
DEFAULT_THETA_I = 0.1
#: Guidance gain K_z [1/m] (paper, Theorem 1).
DEFAULT_K_Z = 0.4
#: Surge speed of the paper's missions [m/s].
DEFAULT_SURGE = 2.0
#: Length of the paper's mission [s].
MISSION_DURATION = 600.0
#: Control rates accepted for sampled-data control and the embedded controller [Hz]: a
#: sample period from 1 ms to 10 s (a slower loop cannot hold the paper's depth steps, a
#: faster one only multiplies the steps of a 600 s mission).
CONTROL_RATE_RANGE_HZ = (0.1, 1000.0)
