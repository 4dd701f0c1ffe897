"""The extended study: lost loops are reported, the verdict follows the numbers."""

from __future__ import annotations

import numpy as np
import pytest

from auvcas.studies.extended import VARIANTS, ExtendedRow, _verdict, run_extended, write_extended


@pytest.mark.slow
def test_short_study_reports_lost_loops(tmp_path):
    variants = {k: VARIANTS[k] for k in ("ideal", "fault-stuck")}
    rows, results = run_extended(duration=600.0, variants=variants, controllers=("hinf",))
    by = {(r.variant, r.controller): r for r in rows}
    ideal, stuck = by[("ideal", "hinf")], by[("fault-stuck", "hinf")]
    assert ideal.status == "settled"
    # a fin stuck at 210 s during the 2 -> 8 m dive: the loop is lost (measured with the
    # default rho = 1 design: the depth error passes 50 m at t = 546.5 s)
    assert stuck.status == "unbounded" and "depth error exceeds 50 m" in stuck.reason
    assert stuck.settling_s is None and stuck.max_tracking_error_m is None
    # fin travel of the ideal loop is the stern angle's total variation (SimulationResult)
    res = results[("ideal", "hinf")]
    assert ideal.fin_travel_rad == float(np.sum(np.abs(np.diff(res.delta))))
    files = write_extended(rows, results, tmp_path, variants)
    assert sorted(f.name for f in files) == sorted(
        ["extended.csv", "extended.md", "extended_ideal.png", "extended_fault-stuck.png"]
    )
    md = (tmp_path / "extended.md").read_text()
    assert "| fault-stuck | hinf | unbounded | lost | lost |" in md
    assert "fault-stuck / hinf: unbounded (depth error exceeds 50 m" in md
    assert "**fault-stuck**: none degrades least: no controller kept tracking" in md


def _r(variant, ctrl, status, err, travel, settle=50.0):
    return ExtendedRow(variant, ctrl, status, "", settle, err, 1.0, travel)


def test_verdict_ranks_settled_then_error_growth_then_travel():
    rows = [
        _r("ideal", "a", "settled", 0.01, 1.0), _r("ideal", "b", "settled", 0.35, 1.0),
        _r("x", "a", "settled", 0.30, 5.0),  # +0.29 m over its ideal
        _r("x", "b", "settled", 0.45, 9.0),  # +0.10 m over its ideal: degrades least
        _r("x", "c", "unbounded", None, 3.0, None),
    ]  # fmt: skip
    v = _verdict(rows, "x")
    assert v.startswith("- **x**: b degrades least") and "Lost the loop: c." in v
    assert "max tracking error 0.45 m" in v and "fin travel 9 rad" in v


def test_verdict_ranks_only_runs_that_kept_tracking():
    # The stuck-fin PID case: bounded but 34.4 m off its depth.  It must not be ranked;
    # with no run within TRACKING_BOUND_M (0.5 m) the verdict says none degrades least.
    rows = [
        _r("ideal", "pid", "not settled", 1.37, 1.0),
        _r("stuck", "pid", "not settled", 34.4, 0.1, None),
        _r("stuck", "hinf", "unbounded", None, 3.0, None),
    ]  # fmt: skip
    v = _verdict(rows, "stuck")
    assert "none degrades least" in v and "pid (34.4 m)" in v and "Lost the loop: hinf." in v
    rows.append(_r("stuck", "foftsmc", "limit cycle", 0.4, 50.0, None))
    assert _verdict(rows, "stuck").startswith("- **stuck**: foftsmc degrades least")


@pytest.mark.slow
def test_report_prints_the_sigmas_and_their_sources(tmp_path):
    # truth: Sensors.describe() of the variant (the report must render the values used)
    variants = {"noisy": VARIANTS["noisy"]}
    rows, results = run_extended(duration=60.0, variants=variants, controllers=("hinf",))
    md = tmp_path / "extended.md"
    write_extended(rows, results, tmp_path, variants)
    text = md.read_text()
    assert "Sensor noise of `noisy`" in text
    for line in VARIANTS["noisy"].sensors.describe():
        assert f"- {line}" in text
    assert "MTi-300" in text and "Bar30" in text and "no DVL manufacturer figure" in text


@pytest.mark.slow
def test_lqr_baseline_runs_in_the_sampled_loop():
    # truth: the runs' own stern traces (fin travel is their total variation) and the
    # reference (the first 2 m step, settled before 200 s, within 2 % of 2 m at 195 s)
    variants = {k: VARIANTS[k] for k in ("ideal", "sampled")}
    rows, results = run_extended(duration=200.0, variants=variants, controllers=("lqr",))
    for r in rows:
        assert r.status == "settled", r
        res = results[(r.variant, "lqr")]
        assert r.fin_travel_rad == float(np.sum(np.abs(np.diff(res.delta))))
        i = int(np.searchsorted(res.t, 195.0))
        assert abs(res.x[i, 3] - 2.0) <= 0.04
