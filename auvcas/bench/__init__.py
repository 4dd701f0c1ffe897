"""Timings: backends, A/B between checkouts, Monte Carlo, LMI solves, schedules, the scipy loop."""

from __future__ import annotations

from auvcas.bench.ab import (
    ABResult,
    ab_c_backend,
)
from auvcas.bench.backends import (
    BackendComparison,
    BackendRun,
    BenchResult,
    compare_backends,
    run_benchmark,
)
from auvcas.bench.lmi import (
    SolveTiming,
    time_solves,
)
from auvcas.bench.montecarlo import (
    MonteCarloBench,
    run_montecarlo_benchmark,
)
from auvcas.bench.schedule import (
    ScheduleTiming,
    time_schedule,
)
from auvcas.bench.scipy_loop import (
    scipy_mission,
    scipy_rhs,
)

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
]
