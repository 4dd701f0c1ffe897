"""The C toolchain: compiler discovery, the private cache, the generated-C library loaders
and the vector step.  It knows no auvcas type; callers hand it CasADi Functions and C sources.
"""

from __future__ import annotations

from auvcas.core._deprecate import deprecated_getattr
from auvcas.core._lazy import lazy_exports

#: Public name -> where it lives; each loads on first access (PEP 562).
_EXPORTS: dict[str, str] = {
    "BATCH_METRICS": "auvcas.codegen.batch_lib:BATCH_METRICS",
    "BatchOutput": "auvcas.codegen.batch_lib:BatchOutput",
    "CompiledBatch": "auvcas.codegen.batch_lib:CompiledBatch",
    "Segments": "auvcas.codegen.batch_lib:Segments",
    "compiled_batch": "auvcas.codegen.batch_lib:compiled_batch",
    "CFLAGS": "auvcas.codegen.compiler:CFLAGS",
    "PORTABLE_CFLAGS": "auvcas.codegen.compiler:PORTABLE_CFLAGS",
    "STALE_AFTER_S": "auvcas.codegen.compiler:STALE_AFTER_S",
    "build_and_load": "auvcas.codegen.compiler:build_and_load",
    "build_library": "auvcas.codegen.compiler:build_library",
    "cache_dir": "auvcas.codegen.compiler:cache_dir",
    "find_compiler": "auvcas.codegen.compiler:find_compiler",
    "generate": "auvcas.codegen.compiler:generate",
    "load_library": "auvcas.codegen.compiler:load_library",
    "machine_id": "auvcas.codegen.compiler:machine_id",
    "CL_NAME": "auvcas.codegen.mission_lib:CL_NAME",
    "LOOP_FILES": "auvcas.codegen.mission_lib:LOOP_FILES",
    "CompiledMission": "auvcas.codegen.mission_lib:CompiledMission",
    "closed_loop_sources": "auvcas.codegen.mission_lib:closed_loop_sources",
    "compiled_mission": "auvcas.codegen.mission_lib:compiled_mission",
    "config_header": "auvcas.codegen.mission_lib:config_header",
    "library_sizes": "auvcas.codegen.mission_lib:library_sizes",
    "loop_sources": "auvcas.codegen.mission_lib:loop_sources",
    "PERIOD_FILES": "auvcas.codegen.period_lib:PERIOD_FILES",
    "PLANT_NAME": "auvcas.codegen.period_lib:PLANT_NAME",
    "CompiledPeriod": "auvcas.codegen.period_lib:CompiledPeriod",
    "compiled_period": "auvcas.codegen.period_lib:compiled_period",
    "period_sources": "auvcas.codegen.period_lib:period_sources",
    "LANES": "auvcas.codegen.vector_step:LANES",
    "VECTOR_FILE": "auvcas.codegen.vector_step:VECTOR_FILE",
    "VMATH_FILE": "auvcas.codegen.vector_step:VMATH_FILE",
    "vector_step_source": "auvcas.codegen.vector_step:vector_step_source",
}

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
_deprecated_getattr = deprecated_getattr(
    __name__,
    {
        "batch_library": ("auvcas.codegen.batch_lib", "compiled_batch"),
    },
)

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, fallback=_deprecated_getattr)
