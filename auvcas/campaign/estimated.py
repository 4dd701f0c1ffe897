"""Monte Carlo campaigns with an estimator in the loop, on the Python sampled-data path.

The batched C engines (:mod:`auvcas.campaign.engines`) integrate the continuous loop and
hold no estimator, so a campaign with ``--estimator`` runs each draw of the plan
(:meth:`~auvcas.campaign.montecarlo.CampaignPlan.scenario_of`, the same draws as the C
campaign) through :func:`auvcas.sim.estimated.simulate_estimated` (the plant on the
``rk4`` sampled path), one process per worker.  Run ``i``'s sensor noise is seeded with the
campaign's run seed ``i`` (:func:`auvcas.campaign.draws.run_seeds`), so results do not
depend on the number of workers or their order.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvcas.campaign.montecarlo import CampaignPlan
from auvcas.core.errors import SimulationError
from auvcas.sim.estimated import Estimation, simulate_estimated
from auvcas.sim.metrics import run_status
from auvcas.sim.sampled import Realism, Sensors

__all__ = ["EstimatedCampaign", "EstimatedRun", "run_estimated_campaign"]


@dataclass(frozen=True)
class EstimatedRun:
    """One run of an estimated campaign.

    Attributes
    ----------
    index : int
    status : str
        ``settled``, ``not settled``, ``unbounded``, ``diverged`` or ``diverged (estimator)``.
    sse_pct : float
        Largest steady-state error over the steps [% of the step] (NaN when unbounded or
        diverged).
    settling_s : float
        Largest settling time over the steps [s] (NaN when a step did not settle).
    """

    index: int
    status: str
    sse_pct: float
    settling_s: float


@dataclass(frozen=True)
class EstimatedCampaign:
    """An estimated campaign's runs and its description."""

    runs: tuple[EstimatedRun, ...]
    estimation: str
    control_rate: float

    def summary(self) -> dict[str, Any]:
        """Fractions settled and p50/p95/max of the worst-step SSE [% of the step]."""
        n = len(self.runs)
        sse = np.array([r.sse_pct for r in self.runs if math.isfinite(r.sse_pct)])
        settled = sum(r.status == "settled" for r in self.runs)
        counts: dict[str, int] = {}
        for r in self.runs:
            counts[r.status] = counts.get(r.status, 0) + 1
        pct = (lambda q: float(np.percentile(sse, q))) if sse.size else (lambda q: math.nan)
        return {
            "runs": n, "settled": settled, "settled_fraction": settled / n if n else math.nan,
            "status_counts": counts, "sse_pct_p50": pct(50), "sse_pct_p95": pct(95),
            "sse_pct_max": float(sse.max()) if sse.size else math.nan,
            "estimation": self.estimation, "control_rate_hz": self.control_rate,
            "plant_path": "python sampled loop, rk4",
        }  # fmt: skip


def _one(args: tuple) -> EstimatedRun:
    sc, controller, i, seed, estimation, rate, dt = args
    real = Realism(control_rate=rate, sensors=Sensors(seed=int(seed)))
    try:
        res = simulate_estimated(sc, controller, real, estimation, backend="rk4", dt=dt)
    except SimulationError as exc:
        return EstimatedRun(i, str(getattr(exc, "status", "diverged")), math.nan, math.nan)
    status, _, m = run_status(res)
    if m is None:
        return EstimatedRun(i, str(status), math.nan, math.nan)
    sse = max(s.sse_pct for s in m.steps)
    st = m.worst_settling_time_s
    return EstimatedRun(i, str(status), float(sse), math.nan if st is None else float(st))


def run_estimated_campaign(
    plan: CampaignPlan,
    estimation: Estimation,
    control_rate: float,
    workers: int = 1,
    progress: Callable[[int, int], None] | None = None,
    on_run: Callable[[EstimatedRun], None] | None = None,
) -> EstimatedCampaign:
    """Run every draw of ``plan`` with ``estimation`` at ``control_rate`` [Hz].

    Results are sorted by run index and do not depend on ``workers``; ``on_run`` sees
    each run as it finishes (in index order).
    """
    seeds = plan.draws.seeds
    jobs = [(plan.scenario_of(i), plan.controller, i, int(seeds[i]) % (2**63), estimation,
             control_rate, plan.dt) for i in range(plan.spec.runs)]  # fmt: skip
    out: list[EstimatedRun] = []
    if workers <= 1:
        for j in jobs:
            out.append(_one(j))
            if on_run:
                on_run(out[-1])
            if progress:
                progress(len(out), len(jobs))
    else:
        with cf.ProcessPoolExecutor(max_workers=workers) as ex:
            for r in ex.map(_one, jobs, chunksize=1):
                out.append(r)
                if on_run:
                    on_run(r)
                if progress:
                    progress(len(out), len(jobs))
    out.sort(key=lambda r: r.index)
    return EstimatedCampaign(tuple(out), estimation.describe(), float(control_rate))
