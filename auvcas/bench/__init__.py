"""Timings: backends, A/B between checkouts, Monte Carlo, LMI solves, schedules, the scipy loop."""

from __future__ import annotations

from auvcas.core._lazy import lazy_exports

#: Public name -> where it lives; each loads on first access (PEP 562).
_EXPORTS: dict[str, str] = {
    "ABResult": "auvcas.bench.ab:ABResult",
    "ab_c_backend": "auvcas.bench.ab:ab_c_backend",
    "BackendComparison": "auvcas.bench.backends:BackendComparison",
    "BackendRun": "auvcas.bench.backends:BackendRun",
    "BenchResult": "auvcas.bench.backends:BenchResult",
    "compare_backends": "auvcas.bench.backends:compare_backends",
    "run_benchmark": "auvcas.bench.backends:run_benchmark",
    "SolveTiming": "auvcas.bench.lmi:SolveTiming",
    "time_solves": "auvcas.bench.lmi:time_solves",
    "MonteCarloBench": "auvcas.bench.montecarlo:MonteCarloBench",
    "run_montecarlo_benchmark": "auvcas.bench.montecarlo:run_montecarlo_benchmark",
    "ScheduleTiming": "auvcas.bench.schedule:ScheduleTiming",
    "time_schedule": "auvcas.bench.schedule:time_schedule",
    "scipy_mission": "auvcas.bench.scipy_loop:scipy_mission",
    "scipy_rhs": "auvcas.bench.scipy_loop:scipy_rhs",
    "cpu_model": "auvcas.bench.cycles:cpu_model",
    "cycles_per_second": "auvcas.bench.cycles:cycles_per_second",
}
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

__all__ = [
    "BackendComparison",
    "BackendRun",
    "BenchResult",
    "compare_backends",
    "run_benchmark",
    "ABResult",
    "ab_c_backend",
    "MonteCarloBench",
    "run_montecarlo_benchmark",
    "SolveTiming",
    "time_solves",
    "ScheduleTiming",
    "time_schedule",
    "scipy_mission",
    "scipy_rhs",
    "cpu_model",
    "cycles_per_second",
]
