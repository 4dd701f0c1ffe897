"""Timing of the LMI solves: first solve (cvxpy compiles the problem) and DPP re-solves.

:func:`time_solves` clears the problem cache, then for each theorem solves once at the first
surge speed (the *first* solve includes building the cvxpy problem and its DPP
canonicalisation) and re-solves at the other speeds (only the parameters change).  It
reports wall-clock seconds of ``problem.solve`` as recorded in the results and of the whole
call (which adds the numpy certificate).  Used by ``scripts/lmi_timing.py`` and meant for a
later ``auvcas bench``; nothing here is asserted in tests.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from auvcas.design import lmi
from auvcas.design import policy as design
from auvcas.model.dynamics import DivingPlaneModel
from auvcas.model.vehicle import paper_vehicle

__all__ = ["SolveTiming", "time_solves"]


@dataclass(frozen=True)
class SolveTiming:
    """Timings of one theorem's solves.

    Attributes
    ----------
    name : str
        ``"Theorem 2"`` (analysis) or a scenario name (its :func:`auvcas.design.policy.design`).
    first_solve_s : float
        ``problem.solve`` seconds of the first solve (includes compilation).
    first_call_s : float
        Whole first call (solve + certificate) [s].
    resolve_s : list of float
        ``problem.solve`` seconds of each re-solve at another surge speed.
    recall_s : list of float
        Whole re-solve calls [s].
    surges : list of float
        Surge speeds [m/s], first one first.
    """

    name: str
    first_solve_s: float
    first_call_s: float
    resolve_s: list[float] = field(default_factory=list)
    recall_s: list[float] = field(default_factory=list)
    surges: list[float] = field(default_factory=list)

    @property
    def median_resolve_s(self) -> float:
        """Median ``problem.solve`` seconds of the re-solves."""
        return statistics.median(self.resolve_s) if self.resolve_s else float("nan")

    @property
    def median_recall_s(self) -> float:
        """Median seconds of the whole re-solve calls."""
        return statistics.median(self.recall_s) if self.recall_s else float("nan")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict including the medians."""
        return {
            "name": self.name,
            "first_solve_s": self.first_solve_s,
            "first_call_s": self.first_call_s,
            "median_resolve_s": self.median_resolve_s,
            "median_recall_s": self.median_recall_s,
            "resolve_s": list(self.resolve_s),
            "recall_s": list(self.recall_s),
            "surges": list(self.surges),
        }


def time_solves(
    surges: Sequence[float] = (2.0, 1.0, 1.5, 2.5, 3.0, 1.25, 1.75, 2.25),
) -> list[SolveTiming]:
    """Time Theorem 2 and the three scenario designs over several surge speeds.

    Parameters
    ----------
    surges : sequence of float
        Surge speeds U [m/s]; the first is the cold solve, the rest are re-solves.

    Returns
    -------
    list of SolveTiming
        Theorem 2, then ``nominal``, ``perturbed``, ``uncertain``.
    """
    if len(surges) < 1:
        raise ValueError("surges must contain at least one speed")
    model = DivingPlaneModel(paper_vehicle())
    plants = [model.linearize(surge=float(u)) for u in surges]
    lmi.clear_caches()
    out: list[SolveTiming] = []
    jobs: list[tuple[str, Any]] = [("Theorem 2", lambda p: lmi.analyze_nominal(p))]
    for scen in design.SCENARIOS:
        jobs.append((scen, lambda p, s=scen: design.design(s, p)))
    for name, job in jobs:
        solves, calls = [], []
        for plant in plants:
            t0 = time.perf_counter()
            res = job(plant)
            calls.append(time.perf_counter() - t0)
            solves.append(res.solve_time)
        out.append(
            SolveTiming(
                name=name,
                first_solve_s=solves[0],
                first_call_s=calls[0],
                resolve_s=solves[1:],
                recall_s=calls[1:],
                surges=[float(u) for u in surges],
            )
        )
    return out
