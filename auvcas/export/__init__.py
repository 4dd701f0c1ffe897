"""What leaves the package: the embeddable C99 controller, the standalone mission (C) and
the state-space export to python-control, NumPy and MATLAB."""

from __future__ import annotations

from auvcas.export.embedded import (
    ALLOWED_LIBM,
    CTRL_FILES,
    STRICT_CFLAGS,
    CController,
    compiled_controller,
    controller_sources,
    vector_plan,
    write_controller_project,
    write_vectors,
)
from auvcas.export.mission import (
    MissionProject,
    StandaloneMission,
    build_standalone_mission,
    write_mission_project,
)
from auvcas.export.statespace import statespace_arrays, to_statespace, write_statespace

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
