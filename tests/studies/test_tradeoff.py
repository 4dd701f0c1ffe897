"""auvcas.tradeoff: the effort-weight study behind the default rho.

Truth sources: a closed-form phase margin, designs recomputed directly with auvcas.design,
the saturation definition applied by hand to a simulation, and the written files.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from auvcas.design import LMIOptions
from auvcas.design import policy as design
from auvcas.studies import tradeoff


def test_input_margins_closed_form():
    # L(s) = k / (s + 1) with k = 2 (A = -1, B = 1, u = K x with K = -2): |L(jw)| = 1 at
    # w = sqrt(3), phase -60 deg -> PM = 120 deg; the phase never reaches -180: GM = inf.
    gm, pm = tradeoff.input_margins([[-1.0]], [[1.0]], [[-2.0]])
    assert pm == pytest.approx(120.0, abs=1e-6)
    assert math.isinf(gm)


def test_sweep_rows_match_direct_designs(model):
    sw = tradeoff.effort_sweep([0.0, 1.0], scenarios=("perturbed",))
    assert [r.effort_weight for r in sw.rows] == [0.0, 1.0]
    plant = model.linearize(surge=2.0)
    for row in sw.rows:
        direct = design.design(
            "perturbed",
            plant,
            LMIOptions.for_scenario("perturbed", effort_weight=row.effort_weight),
        )
        np.testing.assert_allclose(row.K, direct.K.ravel(), rtol=1e-12)  # deterministic
        assert row.gain_ratio == pytest.approx(np.linalg.norm(direct.K, 2) / 20.0, rel=1e-12)
        A_cl = plant.A + plant.B @ direct.K @ design.guidance_transform(3, 2.0)
        assert row.max_real_eig == pytest.approx(np.max(np.linalg.eigvals(A_cl).real), rel=1e-9)
    # default row marked, and the default satisfies the documented criterion
    assert sw.rows[1].bound_inactive
    assert any(line.lstrip().startswith("1*") for line in sw.table().splitlines())


def test_sweep_keeps_failures_as_rows():
    sw = tradeoff.effort_sweep([1.0], scenarios=("nominal",), surge=0.05)
    (row,) = sw.rows
    assert row.status == "infeasible" and row.K is None and "U^2" in row.error
    assert "infeasible" in sw.table()


@pytest.mark.slow
def test_mission_columns_and_files(tmp_path):
    sw = tradeoff.effort_sweep([1.0], scenarios=("perturbed",), simulate=True)
    (row,) = sw.rows
    # The stern plane saturates at the start of every paper mission (0.1 rad pitch, 2 m step)
    assert row.peak_delta_deg == pytest.approx(25.0, abs=1e-9)
    assert 0 < row.saturated_time_s < 60 and row.settling_time_s is not None
    # saturated time by hand, from the same simulation
    import auvcas

    res = auvcas.simulate(auvcas.scenario("perturbed", gain=np.array(row.K)), backend="rk4")
    limit = auvcas.paper_vehicle().stern_limit
    dt = np.diff(res.t, append=res.t[-1])
    assert row.saturated_time_s == pytest.approx(
        float(np.sum(dt[np.abs(res.delta) >= limit - 1e-9])), rel=1e-12
    )
    paths = sw.write(tmp_path)
    assert {p.name for p in paths} == {"tradeoff.json", "tradeoff.png"}
    data = json.loads((tmp_path / "tradeoff.json").read_text())
    assert data["rows"][0]["saturated_time_s"] == pytest.approx(row.saturated_time_s)


def test_parse_sweep():
    np.testing.assert_allclose(tradeoff.parse_sweep("effort-weight=0:2:5"), [0, 0.5, 1, 1.5, 2])
    for bad in ("rho=0:1:2", "effort-weight=1:0:2", "effort-weight=0:1", "effort-weight=a:b:c"):
        with pytest.raises(ValueError):
            tradeoff.parse_sweep(bad)
    with pytest.raises(ValueError, match="effort weights"):
        tradeoff.effort_sweep([-1.0])
