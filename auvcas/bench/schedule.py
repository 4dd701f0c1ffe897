"""Timing of the gain-schedule design: the 26-point grid schedule and the polytopic design.

:func:`time_schedule` designs the grid schedule (every certificate and the dense check
included) once cold (cvxpy builds the problem) and ``repeats`` times warm (the cached DPP
problem is only re-filled), and the polytopic design the same way.  Used by
``auvcas bench``; the target is <= 1 s warm for the grid schedule on a 2-core machine.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvcas.core._deprecate import renamed_keyword
from auvcas.core.names import ScenarioName
from auvcas.design.schedule import design_schedule

__all__ = ["ScheduleTiming", "time_schedule"]

#: Target of the warm 26-point grid schedule [s].
TARGET_WARM_S = 1.0


@dataclass(frozen=True)
class ScheduleTiming:
    """Seconds of the schedule designs.

    Attributes
    ----------
    scenario : str
    points : int
        Design grid points.
    dense_points : int
        Frozen-U points of the dense check.
    grid_cold_s, grid_warm_s : float
        First design, and median of the warm ones (every certificate and the dense check).
    polytopic_cold_s, polytopic_warm_s : float
        The same for the polytopic method (includes the grid design it is compared with).
    polytopic_ratio : float or None
        Polytopic bound / grid bound.
    """

    scenario: str
    points: int
    dense_points: int
    grid_cold_s: float
    grid_warm_s: float
    polytopic_cold_s: float
    polytopic_warm_s: float
    polytopic_ratio: float | None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict with the target."""
        return {**self.__dict__, "target_warm_s": TARGET_WARM_S,
                "meets_target": self.grid_warm_s <= TARGET_WARM_S}  # fmt: skip


def _timed(fn, repeats: int) -> tuple[float, float, Any]:
    t0 = time.perf_counter()
    out = fn()
    cold = time.perf_counter() - t0
    warm = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        warm.append(time.perf_counter() - t0)
    return cold, statistics.median(warm), out


@renamed_keyword("scenario", "case")
def time_schedule(
    case: ScenarioName | str = "perturbed", points: int = 26,
    surge_range: tuple[float, float] = (0.5, 3.0), repeats: int = 3,
) -> ScheduleTiming:  # fmt: skip
    """Time :func:`auvcas.design.schedule.design_schedule` (grid and polytopic)."""
    grid = np.linspace(surge_range[0], surge_range[1], points)
    gc, gw, gs = _timed(lambda: design_schedule(case, grid), repeats)
    pc, pw, ps = _timed(lambda: design_schedule(case, grid, method="polytopic"), repeats)
    ratio = (ps.polytopic or {}).get("conservatism", {}).get("ratio")
    return ScheduleTiming(
        scenario=case, points=points, dense_points=int(gs.dense_check.surges.size),
        grid_cold_s=gc, grid_warm_s=gw, polytopic_cold_s=pc, polytopic_warm_s=pw,
        polytopic_ratio=ratio,
    )  # fmt: skip
