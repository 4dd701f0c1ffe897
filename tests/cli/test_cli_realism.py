"""``auvcas simulate`` realism flags and ``--controller c-sil``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from auvcas.cli import main
from auvcas.codegen import compiler as codegen
from auvcas.model.actuator import Actuator, Fault
from auvcas.sim.sampled import Realism, simulate_realistic
from auvcas.sim.scenarios import scenario


def _json(argv, capsys):
    rc = main([*argv, "--json"])
    return rc, json.loads(capsys.readouterr().out)


@pytest.mark.slow
def test_fault_flag_matches_python(capsys):
    rc, out = _json(
        ["simulate", "--duration", "60", "--fault", "loe:20:0.4", "--backend", "rk4"], capsys
    )
    assert rc == 0 and "fault loe at 20 s (value 0.4)" in out["realism"]
    act = Actuator(fault=Fault(kind="loe", time=20.0, value=0.4))
    res = simulate_realistic(
        scenario("nominal", duration=60.0), realism=Realism(actuator=act), backend="rk4"
    )
    # the same computation on both sides: equal to the last bit of the JSON (17 digits)
    np.testing.assert_array_equal(out["final_state"], res.x[-1])


@pytest.mark.slow
@pytest.mark.skipif(codegen.find_compiler() is None, reason="no C compiler")
def test_c_sil_equals_python_sampled(capsys):
    argv = ["simulate", "--duration", "100", "--control-rate", "10"]
    rc1, py = _json([*argv, "--controller", "hinf"], capsys)
    rc2, c = _json([*argv, "--controller", "c-sil"], capsys)
    assert rc1 == rc2 == 0 and c["controller"] == "c-sil" and c["backend"] == "c"
    # the C controller vs the Python sampled-data controller: round-off, 1e-12
    assert np.abs(np.subtract(c["final_state"], py["final_state"])).max() <= 1e-12


@pytest.fixture(scope="module")
def schedule_file(tmp_path_factory):
    # hand-made: the nominal LMI gain scaled on an uneven grid (no LMI design: fast); the
    # tests compare C with Python on it, not its quality
    from auvcas.design.schedule import GainSchedule
    from auvcas.sim.closed_loop import scenario_controller

    K = np.asarray(scenario_controller(scenario("nominal")).K)
    from auvcas.model.vehicle import coefficient_hash, paper_vehicle

    # marked certified for the paper vehicle: simulate and codegen re-run the certificate
    # on loading (verify_schedule), and this table passes it (alpha = 1 is loose here)
    s = GainSchedule(grid=[1.0, 1.7, 2.3, 3.1], K=np.outer([0.8, 1.0, 1.1, 1.3], K),
                     alpha=np.ones(4), bound=1.0, vehicle="paper", certified=True,
                     vehicle_hash=coefficient_hash(paper_vehicle()))  # fmt: skip
    return s.save(tmp_path_factory.mktemp("sched") / "schedule.json")


@pytest.mark.slow
@pytest.mark.skipif(codegen.find_compiler() is None, reason="no C compiler")
def test_c_sil_scheduled_equals_python_sampled(schedule_file, capsys):
    argv = ["simulate", "--duration", "100", "--control-rate", "10", "--schedule",
            str(schedule_file), "--speed-profile", "0:1.2,100:2.9", "--noise"]  # fmt: skip
    rc1, py = _json([*argv, "--controller", "hinf-scheduled"], capsys)
    rc2, c = _json([*argv, "--controller", "c-sil"], capsys)
    assert rc1 == rc2 == 0 and c["controller"] == "c-sil"
    # the scheduled C controller vs the Python sampled-data ScheduledHinf: round-off, 1e-12
    assert np.abs(np.subtract(c["final_state"], py["final_state"])).max() <= 1e-12
    assert py["controller"] == "hinf-scheduled"


@pytest.mark.parametrize(
    ("argv", "msg"),
    [(["--speed-profile", "0:0.5"], "leaves the schedule's range [1, 3.1] m/s"),
     (["--gain", "1,2,3"], "--gain and --schedule exclude each other")],
)  # fmt: skip
def test_c_sil_schedule_errors(schedule_file, argv, msg, capsys):
    try:
        rc = main(["simulate", "--duration", "10", "--controller", "c-sil", "--control-rate",
                   "10", "--schedule", str(schedule_file), *argv])  # fmt: skip
    except SystemExit as exc:
        rc = exc.code
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert msg in err and len(err.splitlines()) == 1


@pytest.mark.parametrize(
    ("argv", "msg"),
    [(["--gain", "1,2,3"], "--gain and --schedule exclude each other"),
     (["--vehicle", "remus100"], "certified for another vehicle"),
     (["--speed-profile", "0:2"], "do not apply to --controller-only")],
)  # fmt: skip
def test_codegen_schedule_errors(schedule_file, tmp_path, argv, msg, capsys):
    try:
        rc = main(["codegen", "--controller-only", "--rate", "10", "--schedule",
                   str(schedule_file), "--out", str(tmp_path / "o"), *argv])  # fmt: skip
    except SystemExit as exc:
        rc = exc.code
    assert rc == 2 and not (tmp_path / "o").exists()
    err = capsys.readouterr().err.strip()
    assert msg in err and len(err.splitlines()) == 1


@pytest.mark.parametrize(
    ("argv", "msg"),
    [(["--control-rate", "7"], "not a whole multiple of dt = 0.01"),
     (["--controller", "c-sil"], "c-sil needs --control-rate"),
     (["--noise"], "needs a control rate"),
     (["--fault", "melt:3"], "unknown fault kind 'melt'")],
)  # fmt: skip
def test_realism_flag_errors(argv, msg, capsys):
    try:  # argparse type errors exit, ValueErrors of the run return 2
        rc = main(["simulate", "--duration", "10", *argv])
    except SystemExit as exc:
        rc = exc.code
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert msg in err and len(err.splitlines()) == 1


@pytest.mark.slow
def test_named_realism_stuck_is_reported_unbounded(capsys):
    # the stuck fin at 210 s (a -ve fin angle during the 2 -> 8 m dive) loses the loop: the
    # run is reported, with exit 3, not hidden (measured with the default rho = 1 design: the
    # depth error passes 50 m at t = 546.5 s)
    rc, out = _json(["simulate", "--realism", "fault-stuck"], capsys)
    assert rc == 3 and out["status"] in ("unbounded", "diverged")


@pytest.mark.slow
def test_mission_file_realism_equals_flags(tmp_path, capsys):
    f = tmp_path / "m.toml"
    f.write_text(
        "[mission]\nduration = 60.0\n\n[realism]\ncontrol_rate = 20.0\nactuator_tau = 0.2\n"
        'fault = "bias:10:0.02"\nnoise = true\nseed = 4\n'
    )
    rc1, a = _json(["simulate", "--mission", str(f)], capsys)
    flags = ["--control-rate", "20", "--actuator-tau", "0.2", "--fault", "bias:10:0.02",
             "--noise", "--seed", "4"]  # fmt: skip
    rc2, b = _json(["simulate", "--duration", "60", *flags], capsys)
    assert rc1 == rc2 == 0 and a["realism"] == b["realism"]
    assert "fault bias at 10 s (value 0.02)" in a["realism"] and "20 Hz" in a["realism"]
    # the same run: equal to the last digit of the JSON
    assert a["final_state"] == b["final_state"]
    # a flag overrides the file
    rc3, c = _json(["simulate", "--mission", str(f), "--control-rate", "10"], capsys)
    assert "10 Hz" in c["realism"]


@pytest.mark.parametrize(
    ("table", "msg"),
    [('fault = "melt:1"', "realism.fault: unknown fault kind 'melt'"),
     ("control_rate = -1.0", "realism.control_rate: control_rate must be > 0"),
     ("noise = 1", "realism.noise: must be true or false"),
     ("colour = 1", "unknown field realism.'colour'"),
     ('scenario = "fast"', "unknown realism preset 'fast'")],
)  # fmt: skip
def test_mission_file_realism_errors(tmp_path, table, msg):
    from auvcas.sim.mission_file import load_mission
    from auvcas.sim.sampled import realism_from_mapping

    f = tmp_path / "m.toml"
    f.write_text(f"[mission]\nduration = 60.0\n\n[realism]\n{table}\n")
    m = load_mission(f)
    with pytest.raises(ValueError, match=msg):
        realism_from_mapping(m.realism, filename=str(f))
