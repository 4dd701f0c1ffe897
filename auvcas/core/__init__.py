"""The ground floor: errors, names and defaults, named vector layouts, the paper's printed
values, and the small I/O, memo and validation helpers everything else uses.
"""

from __future__ import annotations

from auvcas.core._lazy import lazy_exports

#: Public name -> where it lives; each loads on first access (PEP 562).
_EXPORTS: dict[str, str] = {
    "Layout": "auvcas.core.layout:Layout",
    "Unpacked": "auvcas.core.layout:Unpacked",
    "DEFAULT_DT": "auvcas.core.names:DEFAULT_DT",
    "DEFAULT_K_Z": "auvcas.core.names:DEFAULT_K_Z",
    "DEFAULT_SURGE": "auvcas.core.names:DEFAULT_SURGE",
    "DEFAULT_THETA_I": "auvcas.core.names:DEFAULT_THETA_I",
    "MISSION_DURATION": "auvcas.core.names:MISSION_DURATION",
    "BackendName": "auvcas.core.names:BackendName",
    "ControllerName": "auvcas.core.names:ControllerName",
    "RunStatus": "auvcas.core.names:RunStatus",
    "ScenarioName": "auvcas.core.names:ScenarioName",
    "load_paper_values": "auvcas.core.paper:load_paper_values",
    "paper_gain": "auvcas.core.paper:paper_gain",
    "paper_plant_matrices": "auvcas.core.paper:paper_plant_matrices",
}
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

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
