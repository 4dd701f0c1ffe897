"""Names and defaults shared by the library, the CLI, the report and the scripts.

Import-light on purpose (standard library only): the CLI reads its choices and defaults
from here before anything heavy is imported.  Every prose sentence that states a default
is rendered from these objects, never from a copied literal.
"""

from __future__ import annotations

from enum import StrEnum

__all__ = [
    "DEFAULT_DT",
    "DEFAULT_K_Z",
    "DEFAULT_SURGE",
    "DEFAULT_THETA_I",
    "MISSION_DURATION",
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
    """Simulation backends: generated C, CasADi RK4, CVODES reference."""

    C = "c"
    RK4 = "rk4"
    CVODES = "cvodes"


class ControllerName(StrEnum):
    """Depth controllers by name."""

    HINF = "hinf"
    FOFTSMC = "foftsmc"
    PID = "pid"
    OPEN_LOOP = "open-loop"
    HINF_SCHEDULED = "hinf-scheduled"


class RunStatus(StrEnum):
    """How a mission ended (``auvcas.sim.metrics.run_status``)."""

    SETTLED = "settled"
    NOT_SETTLED = "not settled"
    UNBOUNDED = "unbounded"
    DIVERGED = "diverged"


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
