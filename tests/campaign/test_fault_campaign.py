"""The fault campaign's pieces: the fault law and the tracking criterion.

Truth sources: the law's stated ranges; a depth record built by hand with a known worst
error outside the step transients.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from auvcas.campaign.fault_campaign import FaultLaw, tracked
from auvcas.sim.scenarios import scenario


def test_fault_law_draws_within_its_ranges():
    law = FaultLaw()
    rng = np.random.default_rng(0)
    faults = [law.draw(rng) for _ in range(300)]
    assert {f.kind for f in faults} == {"loe", "stuck", "hardover"}
    for f in faults:
        assert 50.0 <= f.time <= 550.0
        if f.kind == "loe":
            assert 0.3 <= f.value <= 1.0
        if f.kind == "hardover":
            assert f.value in (-1.0, 1.0)


def test_tracked_ignores_only_the_step_transients():
    sc = scenario("nominal")  # steps at 0, 200, 400 s
    t = np.arange(0.0, 600.01, 1.0)
    z_ref = sc.depth_steps.at(t)
    z = z_ref.copy()
    z[t == 150.0] += 3.0  # 150 s: after the 0-100 s transient, judged
    z[t == 250.0] += 9.0  # inside the 200-300 s transient: not judged
    res = SimpleNamespace(t=t, x=np.column_stack([np.zeros((t.size, 3)), z]), z_ref=z_ref)
    ok, worst = tracked(res, sc, 0.5, 100.0)
    assert not ok and worst == pytest.approx(3.0)
    res.x[t == 150.0, 3] -= 3.0
    ok, worst = tracked(res, sc, 0.5, 100.0)
    assert ok and worst == pytest.approx(0.0)
