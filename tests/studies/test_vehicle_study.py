"""``auvcas reproduce --vehicle remus100``: the study on a real vehicle (designs, FOFTSMC,
PID baseline, scaled disturbance), written as one set; numbers re-derived independently."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import auvcas
from auvcas.core import _io
from auvcas.model.presets import remus100
from auvcas.studies.vehicle import scaled_uncertainty

#: Whole-study tests (notebooks, scripts, full reproductions): the slow suite.
pytestmark = pytest.mark.slow


def test_scaling_factors_are_the_stated_norm_ratios():
    v = remus100()
    dist, unc, f = scaled_uncertainty(v, 1.5)
    B = auvcas.DivingPlaneModel(v).linearize(1.5).B
    B0 = auvcas.DivingPlaneModel(auvcas.paper_vehicle()).linearize(2.0).B
    assert f["D_i"] == pytest.approx(np.linalg.norm(B) / np.linalg.norm(B0), rel=1e-12)
    assert dist.g1 == pytest.approx(0.01 * f["D_i"], rel=1e-12) and dist.W_u == 0.01
    np.testing.assert_allclose(unc.N, auvcas.model.disturbance.UncertaintyModel().N * f["N"])


@pytest.fixture(scope="module")
def remus_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("remus") / "out"
    run = subprocess.run(
        [sys.executable, "-m", "auvcas", "reproduce", "--vehicle", "remus100", "--out",
         str(out), "--json"], capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    return out, json.loads(run.stdout)


def test_study_writes_a_complete_set_with_the_pid_baseline(remus_out):
    out, data = remus_out
    assert _io.verify_manifest(out)
    for f in ("table.md", "report.md", "results.json", "perturbed_comparison.png"):
        assert (out / f).is_file()
    rows = data["table"]
    assert {r["controller"] for r in rows} == {"hinf", "foftsmc", "pid", "lqr"}
    assert len(rows) == 12  # 3 scenarios x 4 controllers, every one reported
    # the LQI baseline's loop: Kalman's |S| <= 1 of any single-input LQR loop
    res = json.loads((out / "results.json").read_text())
    assert res["lqr"]["stable_linear_loop"] and res["lqr"]["margins"]["peak_S"] <= 1 + 1e-6
    assert "LQR/LQI" in (out / "report.md").read_text()
    assert "scaled to the vehicle" in (out / "report.md").read_text()


def test_study_rows_match_an_independent_rerun(remus_out):
    """The PID row of the perturbed scenario against simulate() + metrics run here."""
    out, data = remus_out
    res = json.loads((out / "results.json").read_text())
    v = remus100()
    dist, unc, _ = scaled_uncertainty(v, v.nominal_speed)
    sc = auvcas.scenario("perturbed", vehicle=v, surge=v.nominal_speed, disturbance=dist)
    pid = auvcas.control.pid.PIDAutopilot.tuned(v, v.nominal_speed)
    assert pid.Kp == pytest.approx(res["pid"]["Kp"], rel=1e-12)
    m = auvcas.mission_metrics(auvcas.simulate(sc, pid, backend="rk4"))
    row = next(
        r for r in data["table"] if r["scenario"] == "perturbed" and r["controller"] == "pid"
    )
    # study ran the c backend: c vs rk4 agree to 1e-9 m, settling on a 0.01-s grid may
    # move by one sample at most
    assert row["settling_s"] == pytest.approx(m.worst_settling_time_s, abs=0.011)


def test_hinf_about_the_trim_holds_the_trim():
    """design_point="trim": at the trim state at the commanded depth the law commands the
    trim fin angle, so the trim is an equilibrium of the closed loop (truth: the trim
    solver's residual, 1e-10, and its delta)."""
    from auvcas.model.trim import trim
    from auvcas.sim.closed_loop import build_closed_loop

    v = remus100()
    tr = trim(v, 1.5)
    sc = auvcas.scenario("nominal", vehicle=v, surge=1.5, design_point="trim")
    K = auvcas.resolve_gain(sc)
    cl = build_closed_loop(sc, auvcas.HinfController(K))
    x = np.array([*tr.point, 4.0])  # at the commanded depth z_ref = 4 m
    xdot, delta, _ = (np.asarray(a).ravel() for a in cl.rhs(0.0, x, 4.0, 1.5, cl.pc, cl.pp))
    assert float(delta[0]) == pytest.approx(tr.delta, abs=1e-12)  # same sums, round-off
    np.testing.assert_allclose(xdot, 0.0, atol=1e-10)  # the trim residual bound
    # about the origin (the paper's law) the same state is not held
    plain = build_closed_loop(
        auvcas.scenario("nominal", vehicle=v, surge=1.5, gain=K, design_point="origin"),
        auvcas.HinfController(K),
    )
    d2 = float(np.asarray(plain.rhs(0.0, x, 4.0, 1.5, plain.pc, plain.pp)[1]).ravel()[0])
    assert abs(d2 - tr.delta) > 1e-3
