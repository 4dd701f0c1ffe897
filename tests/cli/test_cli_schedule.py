"""CLI ``schedule`` and ``simulate/codegen --schedule``; the ramp script run headless.

Truth sources: the schedule re-designed in this process (deterministic LMI), the Python
RK4 backend for the standalone C mission, and ``compare_on_ramp`` run here for the script.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from _cli import run_cli

import auvcas
from auvcas.cli import main
from auvcas.codegen.compiler import find_compiler
from auvcas.design.schedule import design_schedule

REPO = Path(__file__).resolve().parents[2]
PNG = b"\x89PNG\r\n\x1a\n"


_run = run_cli


@pytest.fixture(scope="module")
def schedule_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("sched")
    rc = main(["schedule", "--scenario", "perturbed", "--surge-min", "0.5", "--surge-max", "3",
               "--points", "26", "--out", str(out)])  # fmt: skip
    assert rc == 0
    return out / "schedule.json"


@pytest.mark.slow
def test_schedule_out_and_json(schedule_file, capsys):
    data = json.loads(schedule_file.read_text())
    assert (schedule_file.parent / "schedule.png").read_bytes()[:8] == PNG
    ref = design_schedule("perturbed", np.linspace(0.5, 3.0, 26))
    np.testing.assert_array_equal(np.array(data["K"]), ref.K)  # same LMI, deterministic
    assert data["method"] == "grid" and data["certified"] and len(data["certificates"]) == 26
    rc, out, _ = _run(["schedule", "--scenario", "nominal", "--points", "3", "--json"], capsys)
    assert rc == 0
    d = json.loads(out)
    # the three asked-for points stay; the dense check may refine an interval (here it adds
    # 1.125 m/s: the running loop and the local alpha bound are checked between the points)
    assert {0.5, 1.75, 3.0} <= set(d["grid"]) and d["grid"] == sorted(d["grid"])
    assert d["certified"] and d["dense_check"]["points"] >= 21
    assert {"A_cl", "B_w", "C_z", "D_zw", "alpha"} <= set(d["certificates"][0])


@pytest.mark.slow
def test_schedule_polytopic_text(capsys):
    rc, out, _ = _run(["schedule", "--scenario", "perturbed", "--points", "6", "--method",
                       "polytopic"], capsys)  # fmt: skip
    assert rc == 0 and "polytopic bound" in out


@pytest.mark.parametrize(
    "argv",
    [
        ["--surge-min", "3", "--surge-max", "1"],
        ["--surge-min", "0"],
        ["--surge-min", "-1"],
        ["--points", "1"],
    ],
)
def test_schedule_bad_input_exit_2(argv, capsys):
    rc, out, err = _run(["schedule", "--scenario", "nominal", *argv], capsys)
    assert rc == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.mark.slow
def test_schedule_infeasible_exit_1(capsys):
    rc, _, err = _run(["schedule", "--scenario", "uncertain", "--method", "polytopic"], capsys)
    assert rc == 1 and err.startswith("error:") and "largest feasible sub-interval" in err


@pytest.mark.slow
def test_simulate_with_schedule(schedule_file, capsys):
    argv = ["simulate", "--scenario", "perturbed", "--schedule", str(schedule_file),
            "--speed-profile", "0:0.8,20:0.8,30:2.5", "--duration", "40", "--backend", "rk4",
            "--json"]  # fmt: skip
    rc, out, _ = _run(argv, capsys)
    assert rc == 0
    d = json.loads(out)
    assert d["controller"] == "hinf-scheduled"
    from auvcas.control.scheduled_hinf import ScheduledHinf

    prof = auvcas.SpeedProfile(((0.0, 0.8), (20.0, 0.8), (30.0, 2.5)))
    sc = auvcas.scenario("perturbed", speed=prof, duration=40.0)
    ref = auvcas.simulate(sc, ScheduledHinf(auvcas.design.schedule.load_schedule(schedule_file)),
                          backend="rk4")  # fmt: skip
    np.testing.assert_array_equal(d["final_state"], ref.x[-1])


def test_simulate_schedule_errors(schedule_file, tmp_path, capsys):
    base = ["simulate", "--scenario", "perturbed", "--duration", "5", "--backend", "rk4"]
    rc, _, err = _run([*base, "--schedule", str(schedule_file), "--speed-profile", "0:0.3"],
                      capsys)  # fmt: skip
    assert rc == 2 and "leaves the schedule's range" in err and len(err.splitlines()) == 1
    rc, _, err = _run([*base, "--schedule", str(schedule_file), "--speed-profile", "0:0.3",
                       "--allow-extrapolation"], capsys)  # fmt: skip
    assert rc == 0 and "warning:" in err and "clamped" in err
    bad = tmp_path / "x.json"
    bad.write_text("[1, 2]")
    rc, _, err = _run([*base, "--schedule", str(bad)], capsys)
    assert rc == 2 and "not a gain schedule" in err and len(err.splitlines()) == 1
    rc, _, err = _run([*base, "--controller", "hinf-scheduled"], capsys)
    assert rc == 2 and "--schedule" in err


@pytest.mark.slow
@pytest.mark.skipif(find_compiler() is None or shutil.which("make") is None,
                    reason="no C compiler or make")  # fmt: skip
def test_standalone_c_mission_runs_the_schedule(schedule_file, tmp_path):
    from auvcas.control.scheduled_hinf import ScheduledHinf
    from auvcas.design.schedule import load_schedule
    from auvcas.export.mission import build_standalone_mission

    prof = auvcas.SpeedProfile(((0.0, 0.8), (20.0, 0.8), (40.0, 2.5)))
    sc = auvcas.scenario("nominal", speed=prof, duration=60.0)
    ctrl = ScheduledHinf(load_schedule(schedule_file))
    m = build_standalone_mission(tmp_path / "proj", sc, controller=ctrl)
    assert m.max_abs_diff <= 1e-9  # c vs rk4: the same RK4 step, rounding only
    assert main(["codegen", "--out", str(tmp_path / "cli"), "--schedule", str(schedule_file),
                 "--speed-profile", "0:0.8,300:2.5"]) == 0  # fmt: skip
    # the CLI project: built and run as written, against Python RK4 of the same mission
    sc_cli = auvcas.scenario("nominal", speed=auvcas.SpeedProfile(((0.0, 0.8), (300.0, 2.5))))
    m = build_standalone_mission(tmp_path / "cli", sc_cli, write=False, controller=ctrl)
    assert m.max_abs_diff <= 1e-9
    n_table = ctrl.layout().size  # the table is data (the generated header), not code
    assert f"PC[{n_table}]" in (tmp_path / "cli" / "mission_data.h").read_text()


@pytest.mark.slow
def test_schedule_ramp_script(tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(REPO))
    run = subprocess.run(
        [sys.executable, str(REPO / "scripts" / "schedule_ramp.py"), "--out", "o",
         "--duration", "60", "--backend", "c"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "o" / "schedule_ramp.png").read_bytes()[:8] == PNG
    data = json.loads((tmp_path / "o" / "schedule_ramp.json").read_text())
    from auvcas.studies.ramp import compare_on_ramp

    ref = compare_on_ramp(duration=60.0, backend="c")
    np.testing.assert_array_equal(data["fixed"]["final_state"], ref.fixed.result.x[-1])
    np.testing.assert_array_equal(data["scheduled"]["final_state"], ref.scheduled.result.x[-1])
    assert "saturated" in run.stdout


def test_default_range_stays_inside_the_vehicle_envelope(capsys):
    # truth: remus100's speed_range (0.5, 2.5) m/s; the default grid ends at 2.5, not 3.
    # (--surge-min 1: at 0.5 m/s remus100's running loop about the origin is unstable,
    # +0.0054 1/s, and the schedule is refused; the trim design point is not scheduled yet)
    from auvcas.model.presets import remus100

    argv = ["schedule", "--scenario", "nominal", "--vehicle", "remus100", "--points", "2",
            "--surge-min", "1", "--json"]  # fmt: skip
    rc = main(argv)
    data = json.loads(capsys.readouterr().out)
    assert rc == 0 and data["grid"][-1] == remus100().speed_range[1] == 2.5
