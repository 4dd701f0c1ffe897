"""The manoeuvre helper: the suggested stern profile is flyable and flies as predicted.

Truth sources: CVODES (rtol 1e-10) through ``auvcas.sim.simulate`` with the open-loop
controller (an integrator independent of the helper's RK4 map), the stern limit of the
vehicle, and the mission-file loader.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from _cli import run_cli

from auvcas.identify.manoeuvre import fly_profile, suggest_manoeuvre
from auvcas.model.presets import remus100
from auvcas.sim.controllers import make_controller
from auvcas.sim.mission_file import apply_mission, load_mission
from auvcas.sim.scenarios import scenario
from auvcas.sim.simulation import simulate

FREE = ("Z_uw", "M_uw", "M_uq", "M_uuds")


@pytest.mark.slow
def test_suggested_profile_is_flown_as_predicted(tmp_path, capsys):
    v = remus100()
    out = tmp_path / "m.toml"
    rc, text, err = run_cli(["identify", "--suggest-manoeuvre", "--vehicle", "remus100",
                             "--free", ",".join(FREE), "--out", str(out)], capsys)  # fmt: skip
    assert rc == 0, err
    m = suggest_manoeuvre(v, FREE)
    assert m.profile() in text
    assert all(abs(d) <= v.stern_limit for _, d in m.knots)
    assert m.max_pitch <= np.radians(30.0)
    mission = load_mission(out)
    sc = apply_mission(scenario("nominal", vehicle=v, surge=m.surge), mission)
    assert sc.x0 == m.x0 and sc.duration == m.duration
    res = simulate(sc, make_controller("open-loop", sc, knots=m.knots), backend="cvodes", dt=0.1)
    pred = fly_profile(v, m.knots, m.surge, m.duration, x0=m.x0)
    got = np.interp(pred.t, res.t, res.x[:, 2])
    # RK4 at 0.05 s against CVODES: the open-loop unstable pitch mode amplifies the
    # ~1e-7 local error by e^(0.42 * 10) ~ 70 over the manoeuvre; 1e-4 rad is 3 % of sigma
    assert np.max(np.abs(got - pred.outputs["theta"])) < 1e-4


@pytest.mark.slow
def test_more_free_coefficients_never_improve_the_worst_direction():
    # interlacing of singular values: adding a column to S cannot raise its smallest
    # singular value, whatever profile the helper picks for each set
    v = dataclasses.replace(remus100())
    two = suggest_manoeuvre(v, FREE[:2])
    four = suggest_manoeuvre(v, FREE)
    assert four.min_singular_value <= two.min_singular_value * (1 + 1e-9)
