"""The ground floor: errors, names and defaults, named vector layouts, the paper's printed
values, and the small I/O, memo and validation helpers everything else uses.
"""

from __future__ import annotations

from auvcas.core.layout import (
    Layout,
    Unpacked,
)
from auvcas.core.names import (
    DEFAULT_DT,
    DEFAULT_K_Z,
    DEFAULT_SURGE,
    DEFAULT_THETA_I,
    MISSION_DURATION,
    BackendName,
    ControllerName,
    RunStatus,
    ScenarioName,
)
from auvcas.core.paper import (
    load_paper_values,
    paper_gain,
    paper_plant_matrices,
)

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
    "Layout",
    "Unpacked",
    "load_paper_values",
    "paper_gain",
    "paper_plant_matrices",
]
