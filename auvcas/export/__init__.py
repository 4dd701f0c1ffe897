"""What leaves the package: the embeddable C99 controller, the standalone mission (C) and
the state-space export to python-control, NumPy and MATLAB."""

from __future__ import annotations

from auvcas.core._lazy import lazy_exports

#: Public name -> where it lives; each loads on first access (PEP 562).
_EXPORTS: dict[str, str] = {
    "ALLOWED_LIBM": "auvcas.export.embedded:ALLOWED_LIBM",
    "CTRL_FILES": "auvcas.export.embedded:CTRL_FILES",
    "STRICT_CFLAGS": "auvcas.export.embedded:STRICT_CFLAGS",
    "CController": "auvcas.export.embedded:CController",
    "compiled_controller": "auvcas.export.embedded:compiled_controller",
    "controller_sources": "auvcas.export.embedded:controller_sources",
    "vector_plan": "auvcas.export.embedded:vector_plan",
    "write_controller_project": "auvcas.export.embedded:write_controller_project",
    "write_vectors": "auvcas.export.embedded:write_vectors",
    "MissionProject": "auvcas.export.mission:MissionProject",
    "StandaloneMission": "auvcas.export.mission:StandaloneMission",
    "build_standalone_mission": "auvcas.export.mission:build_standalone_mission",
    "write_mission_project": "auvcas.export.mission:write_mission_project",
    "statespace_arrays": "auvcas.export.statespace:statespace_arrays",
    "to_statespace": "auvcas.export.statespace:to_statespace",
    "write_statespace": "auvcas.export.statespace:write_statespace",
}
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

__all__ = [
    "ALLOWED_LIBM",
    "CController",
    "CTRL_FILES",
    "STRICT_CFLAGS",
    "compiled_controller",
    "controller_sources",
    "vector_plan",
    "write_controller_project",
    "write_vectors",
    "MissionProject",
    "StandaloneMission",
    "build_standalone_mission",
    "write_mission_project",
    "statespace_arrays",
    "to_statespace",
    "write_statespace",
]
