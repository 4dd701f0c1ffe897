"""Wall-clock medians for the benchmarks (``auvcas bench``)."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

__all__ = ["median_seconds"]


def median_seconds(fn: Callable[[], object], repeats: int) -> float:
    """Median wall time [s] of ``repeats`` calls of ``fn`` (``time.perf_counter``).

    Examples
    --------
    >>> median_seconds(lambda: None, 3) >= 0.0
    True
    """
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)
