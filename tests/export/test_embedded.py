"""The embeddable C99 controller: flags, symbols, vectors, make test, SIL.

Fixed gain and gain schedule.  The schedule here is hand-made (the nominal LMI gain scaled
by 0.8, 1, 1.1, 1.3 on an uneven grid 1, 1.7, 2.3, 3.1 m/s): the tests check that the C
evaluates the same K(U) as Python, not that the gains are good, and an LMI design would
cost seconds.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

import auvcas
from auvcas.codegen import compiler as codegen
from auvcas.control.hinf import HinfController
from auvcas.control.scheduled_hinf import ScheduledHinf
from auvcas.design.schedule import GainSchedule, interpolate_gain
from auvcas.export.embedded import (
    ALLOWED_LIBM,
    STRICT_CFLAGS,
    CController,
    controller_sources,
    vector_plan,
)
from auvcas.model.speed import SpeedProfile
from auvcas.model.vehicle import coefficient_hash
from auvcas.sim.closed_loop import build_closed_loop, scenario_controller
from auvcas.sim.sampled import Realism, Sensors, reference_vectors, simulate_realistic

CC = codegen.find_compiler()
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler")


@pytest.fixture(scope="module")
def loop():
    sc = auvcas.scenario("nominal")
    return sc, build_closed_loop(sc, scenario_controller(sc))


GRID = np.array([1.0, 1.7, 2.3, 3.1])
SCALE = np.array([0.8, 1.0, 1.1, 1.3])


@pytest.fixture(scope="module")
def schedule(loop):
    _, cl = loop
    K = np.outer(SCALE, cl.controller.K)
    # marked certified for the paper vehicle: the CLI re-runs the certificate on loading
    # (verify_schedule), and this table passes it (alpha = 1 is loose for these gains)
    return GainSchedule(
        grid=GRID,
        K=K,
        alpha=np.ones(4),
        bound=1.0,
        vehicle="paper",
        certified=True,
        vehicle_hash=coefficient_hash(auvcas.paper_vehicle()),
    )


@pytest.fixture(scope="module")
def sched_loop(schedule):
    sc = auvcas.scenario("nominal", speed=SpeedProfile(((0.0, 1.2), (100.0, 2.9))), duration=100.0)
    return sc, build_closed_loop(sc, ScheduledHinf(schedule))


@needs_cc
@pytest.mark.parametrize("which", ["fixed", "scheduled"])
def test_strict_flags_and_symbols(which, loop, sched_loop, tmp_path):
    _, cl = loop if which == "fixed" else sched_loop
    for name, text in controller_sources(cl.controller, cl.ctx, 10.0).items():
        (tmp_path / name).write_text(text)
    obj = tmp_path / "auvcas_ctrl.o"
    # -O0 so that no libm call is inlined away: every call the source makes is visible
    cmd = [CC, *STRICT_CFLAGS, "-O0", "-c", "-o", str(obj), str(tmp_path / "auvcas_ctrl.c")]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("no nm")
    out = subprocess.run([nm, str(obj)], check=True, capture_output=True, text=True).stdout
    undefined = {ln.split()[-1] for ln in out.splitlines() if ln.split()[-2:-1] == ["U"]}
    assert undefined <= ALLOWED_LIBM, undefined - ALLOWED_LIBM  # no malloc, printf, fmin...
    # no writable globals: no data (D/d), bss (B/b) or common (C) symbols
    kinds = {ln.split()[-2] for ln in out.splitlines() if len(ln.split()) >= 2}
    assert not kinds & set("DdBbC"), out
    # the table compiles too, and holds the only global, a const (read-only) one
    tab = tmp_path / "tab.o"
    src = str(tmp_path / "auvcas_ctrl_table.c")
    subprocess.run([CC, *STRICT_CFLAGS, "-c", "-o", str(tab), src], check=True, capture_output=True)
    tout = subprocess.run([nm, str(tab)], check=True, capture_output=True, text=True).stdout
    assert [ln.split()[-2:] for ln in tout.splitlines()] == [["R", "auvcas_ctrl_default"]]


@needs_cc
def test_c_gain_table_matches_python(schedule, sched_loop):
    # truth: auvcas.design.schedule.interpolate_gain (numpy.interp per entry, clamped), a different
    # formula from the C's hat functions: round-off only, 1e-13 on |K| <= 6.8 (measured
    # 8.9e-16); exact (==) at the grid speeds, where one hat weight is exactly 1
    _, cl = sched_loop
    c = CController(cl.controller, cl.ctx, 10.0)
    us = np.concatenate([np.linspace(0.3, 4.0, 371), GRID, [GRID[0] - 1e-9, GRID[-1] + 1e-9]])
    got = np.array([c.gain(u) for u in us])
    np.testing.assert_allclose(got, interpolate_gain(GRID, schedule.K, us), rtol=0, atol=1e-13)
    np.testing.assert_array_equal(np.array([c.gain(u) for u in GRID]), schedule.K)
    np.testing.assert_array_equal(c.gain(0.1), schedule.K[0])  # clamped below
    np.testing.assert_array_equal(c.gain(9.0), schedule.K[-1])  # clamped above
    # a fixed gain is a one-row table: K(U) = K exactly at every speed
    sc0 = auvcas.scenario("nominal")
    cl0 = build_closed_loop(sc0, scenario_controller(sc0))
    c0 = CController(cl0.controller, cl0.ctx, 10.0)
    for u in (0.2, 2.0, 7.0):
        np.testing.assert_array_equal(c0.gain(u), cl0.controller.K)


@pytest.mark.slow
@needs_cc
def test_scheduled_c_matches_python_vectors(schedule, sched_loop):
    # truth: the Python (CasADi) sampled-data ScheduledHinf; the same formulas evaluated in
    # C: round-off only, 1e-12 rad (measured 0 on the 10-Hz vectors of the CLI)
    sc, cl = sched_loop
    sc_v, speeds = vector_plan(sc, cl.controller)
    # the plan covers the nodes, the midpoints and beyond both ends (clamped K)
    assert set(GRID) <= set(speeds) and speeds[0] < GRID[0] and speeds[-1] > GRID[-1]
    assert sc_v.profile.range == (GRID[0], GRID[-1])
    rows = reference_vectors(sc_v, cl.controller, 10.0, n_random=300, speeds=speeds)
    assert set(speeds) <= set(rows[:, 5])
    c = CController(cl.controller, cl.ctx, 10.0)
    got = np.array([c.sample(0.0, r[:4], r[4], r[5])[0] for r in rows])
    assert np.abs(got - rows[:, 6]).max() <= 1e-12
    # the table matters: the nominal gain alone misses the vectors by far more than 1e-12
    fixed = CController(HinfController(schedule.K[1]), cl.ctx, 10.0)
    off = np.array([fixed.sample(0.0, r[:4], r[4], r[5])[0] for r in rows])
    assert np.abs(off - rows[:, 6]).max() > 1e-3


@pytest.mark.slow
@needs_cc
def test_c_matches_python_vectors(loop):
    # truth: the Python (CasADi) sampled-data controller; the C is a different evaluation
    # order of the same formulas: round-off only, 1e-12 rad (measured < 1e-15)
    sc, cl = loop
    rows = reference_vectors(sc, cl.controller, 10.0, n_random=500)
    c = CController(cl.controller, cl.ctx, 10.0)
    got = np.array([c.sample(0.0, r[:4], r[4], r[5])[0] for r in rows])
    assert np.abs(got - rows[:, 6]).max() <= 1e-12
    sat = np.abs(rows[:, 6]) >= cl.ctx.stern_limit
    assert sat.sum() > 100 and (~sat).sum() > 1000  # both branches of sat() are exercised


@pytest.mark.slow
@needs_cc
@pytest.mark.skipif(shutil.which("make") is None, reason="no make")
def test_standalone_make_test(tmp_path):
    out = tmp_path / "ctrl"
    cmd = [sys.executable, "-m", "auvcas", "codegen", "--controller-only", "--rate", "20",
           "--out", str(out), "--json"]  # fmt: skip
    info = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    assert info["rate_hz"] == 20.0 and "vectors.csv" in info["files"]
    r = subprocess.run(["make", "-s", "-C", str(out), "test"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "PASS" in r.stdout
    # the self-check can fail: a command off by 1e-9 rad in one vector
    lines = (out / "vectors.csv").read_text().splitlines()
    vals = lines[5].split(",")
    vals[6] = repr(float(vals[6]) + 1e-9)
    lines[5] = ",".join(vals)
    (out / "vectors.csv").write_text("\n".join(lines) + "\n")
    r = subprocess.run(["make", "-s", "-C", str(out), "test"], capture_output=True, text=True)
    assert r.returncode != 0 and "FAIL" in r.stdout


@pytest.mark.slow
@needs_cc
@pytest.mark.skipif(shutil.which("make") is None, reason="no make")
def test_scheduled_make_test(schedule, tmp_path):
    f = schedule.save(tmp_path / "schedule.json")
    out = tmp_path / "ctrl"
    cmd = [sys.executable, "-m", "auvcas", "codegen", "--controller-only", "--rate", "10",
           "--schedule", str(f), "--out", str(out), "--json"]  # fmt: skip
    info = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    assert info["gain"] is None and info["schedule"]["grid"] == GRID.tolist()
    assert "#define AUVCAS_CTRL_NSCHED 4" in (out / "auvcas_ctrl_config.h").read_text()
    r = subprocess.run(["make", "-s", "-C", str(out), "test"], capture_output=True, text=True)
    assert r.returncode == 0 and "PASS" in r.stdout, r.stdout + r.stderr
    # the vectors check the table: one gain entry of the third row off by 1e-6 fails
    tab = out / "auvcas_ctrl_table.c"
    K2 = repr(float(schedule.K[2, 0]))
    text = tab.read_text()
    assert text.count(K2) == 1
    tab.write_text(text.replace(K2, repr(float(schedule.K[2, 0]) + 1e-6)))
    r = subprocess.run(["make", "-s", "-C", str(out), "test"], capture_output=True, text=True)
    assert r.returncode != 0 and "FAIL" in r.stdout


@pytest.mark.slow
@needs_cc
def test_sil_scheduled_mission_equals_python(sched_loop):
    # truth: the Python sampled-data ScheduledHinf mission on a speed ramp 1.2 -> 2.9 m/s;
    # the same plant, the C controller: round-off, 1e-12 (the loop contracts)
    sc, cl = sched_loop
    real = Realism(control_rate=10.0, sensors=Sensors(seed=3))
    py = simulate_realistic(sc, cl.controller, realism=real)
    c = simulate_realistic(
        sc, cl.controller, realism=real, sampler=CController(cl.controller, cl.ctx, 10.0)
    )
    assert np.abs(c.x - py.x).max() <= 1e-12
    assert np.abs(c.delta - py.delta).max() <= 1e-12
    assert np.ptp(c.U) > 1.5  # the ramp crossed most of the table


@pytest.mark.slow
@needs_cc
@pytest.mark.parametrize("sensors", [None, Sensors(seed=5)], ids=["exact", "noisy"])
def test_sil_mission_equals_python(loop, sensors):
    # truth: the Python sampled-data mission; the same plant, the C controller.  These
    # loops contract, so round-off stays round-off: 1e-12 (measured ~1e-16)
    sc, cl = loop
    real = Realism(control_rate=10.0, sensors=sensors)
    py = simulate_realistic(sc, realism=real)
    c = simulate_realistic(sc, realism=real, sampler=CController(cl.controller, cl.ctx, 10.0))
    assert np.abs(c.x - py.x).max() <= 1e-12
    assert np.abs(c.delta - py.delta).max() <= 1e-12


def test_only_hinf_in_c(loop):
    _, cl = loop
    from auvcas.control.foftsmc import FOFTSMC

    with pytest.raises(ValueError, match="H-inf law only, got FOFTSMC"):
        controller_sources(FOFTSMC(), cl.ctx, 10.0)
    with pytest.raises(ValueError, match="control rate must be"):
        controller_sources(cl.controller, cl.ctx, 0.0)
