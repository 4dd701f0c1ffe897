"""Monte Carlo campaigns with an estimator (Python sampled path).

Truth sources: the same draws run one by one through ``simulate_estimated`` (the runner
must add nothing), and the same campaign on one and on two worker processes.
"""

from __future__ import annotations

import math

import pytest

from auvcas.campaign.estimated import run_estimated_campaign
from auvcas.campaign.montecarlo import CampaignSpec, plan_campaign
from auvcas.model.presets import remus100
from auvcas.sim.estimated import Estimation, simulate_estimated
from auvcas.sim.metrics import run_status
from auvcas.sim.sampled import Realism, Sensors


@pytest.mark.slow
def test_results_do_not_depend_on_workers_and_equal_single_runs() -> None:
    spec = CampaignSpec(scenario="perturbed", runs=3, seed=4, vehicle=remus100(), duration=40.0)
    plan = plan_campaign(spec)
    est = Estimation(kind="kf")
    one = run_estimated_campaign(plan, est, 10.0, workers=1)
    two = run_estimated_campaign(plan, est, 10.0, workers=2)

    def rows(c):  # NaN (an unsettled step) compared as text
        return [(r.index, r.status, r.sse_pct, repr(r.settling_s)) for r in c.runs]

    assert rows(one) == rows(two)  # bit-identical: each run is seeded by its own index
    i = 2
    real = Realism(control_rate=10.0, sensors=Sensors(seed=int(plan.draws.seeds[i]) % 2**63))
    res = simulate_estimated(plan.scenario_of(i), plan.controller, real, est, backend="rk4")
    status, _, m = run_status(res)
    assert one.runs[i].status == str(status)
    assert one.runs[i].sse_pct == max(s.sse_pct for s in m.steps)
    assert len({r.sse_pct for r in one.runs}) == 3 and all(
        math.isfinite(r.sse_pct) for r in one.runs
    )
    s = one.summary()
    assert s["runs"] == 3 and s["plant_path"] == "python sampled loop, rk4"
