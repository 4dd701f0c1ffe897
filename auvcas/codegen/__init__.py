"""The C toolchain: compiler discovery, the private cache, the generated-C library loaders
and the vector step.  It knows no auvcas type; callers hand it CasADi Functions and C sources.
"""

from __future__ import annotations

from auvcas.codegen.batch_lib import (
    BATCH_METRICS,
    BatchOutput,
    CompiledBatch,
    Segments,
    compiled_batch,
)
from auvcas.codegen.compiler import (
    CFLAGS,
    PORTABLE_CFLAGS,
    STALE_AFTER_S,
    build_and_load,
    build_library,
    cache_dir,
    find_compiler,
    generate,
    load_library,
    machine_id,
)
from auvcas.codegen.mission_lib import (
    CL_NAME,
    LOOP_FILES,
    CompiledMission,
    closed_loop_sources,
    compiled_mission,
    config_header,
    library_sizes,
    loop_sources,
)
from auvcas.codegen.period_lib import (
    PERIOD_FILES,
    PLANT_NAME,
    CompiledPeriod,
    compiled_period,
    period_sources,
)
from auvcas.codegen.vector_step import (
    LANES,
    VECTOR_FILE,
    VMATH_FILE,
    vector_step_source,
)
from auvcas.core._deprecate import deprecated_getattr

__all__ = [
    "CFLAGS",
    "PORTABLE_CFLAGS",
    "STALE_AFTER_S",
    "build_and_load",
    "build_library",
    "cache_dir",
    "find_compiler",
    "generate",
    "load_library",
    "machine_id",
    "CL_NAME",
    "LOOP_FILES",
    "CompiledMission",
    "closed_loop_sources",
    "compiled_mission",
    "config_header",
    "library_sizes",
    "loop_sources",
    "BATCH_METRICS",
    "BatchOutput",
    "CompiledBatch",
    "Segments",
    "compiled_batch",
    "PERIOD_FILES",
    "PLANT_NAME",
    "CompiledPeriod",
    "compiled_period",
    "period_sources",
    "LANES",
    "VECTOR_FILE",
    "VMATH_FILE",
    "vector_step_source",
]

#: Renamed for one word per concept; the old names warn for one release.
__getattr__ = deprecated_getattr(
    __name__,
    {
        "batch_library": ("auvcas.codegen.batch_lib", "compiled_batch"),
    },
)
