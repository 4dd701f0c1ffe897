"""CLI ``simulate``, ``codegen``, ``bench``: output formats and one-line errors (paper-reading)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from _cli import run_cli

from auvcas.cli import main
from auvcas.core.paper import paper_gain
from auvcas.sim.scenarios import scenario
from auvcas.sim.simulation import simulate

GAIN = "--gain=-3.0375,23.5101,15.333"  # the paper's Case-2 gain


_run = run_cli


def test_simulate_json_matches_python(capsys):
    rc = main(
        [
            "simulate",
            "--scenario",
            "perturbed",
            GAIN,
            "--backend",
            "rk4",
            "--duration",
            "20",
            "--json",
        ]
    )
    out = capsys.readouterr().out
    assert rc == 0
    data = json.loads(out)  # exactly one JSON object
    assert {"steps", "iae", "energy", "total_variation", "backend"} <= set(data)
    assert data["backend"] == "rk4" and len(data["steps"]) == 1
    assert set(data["steps"][0]) == {"settling_time_s", "overshoot_pct", "sse_pct"}
    ref = simulate(scenario("perturbed", gain=paper_gain("perturbed")), backend="rk4", duration=20)
    # same run through the Python API: identical numbers (printed with full precision)
    np.testing.assert_allclose(data["final_state"], ref.x[-1], rtol=1e-15)


def test_simulate_text_and_out(tmp_path, capsys):
    rc = main(
        ["simulate", "--scenario", "uncertain", GAIN, "--approach-angle", "0.2", "--surge", "1.5",
         "--duration", "5", "--dt", "0.05", "--out", str(tmp_path)]
    )  # fmt: skip
    out = capsys.readouterr().out
    assert rc == 0 and "settling" in out and "IAE" in out
    lines = (tmp_path / "trajectory.csv").read_text().splitlines()
    assert lines[0] == "t,w,q,theta,z,delta,z_ref,theta_d,U"
    assert len(lines) == 1 + 101  # 5 s / 0.05 s + 1 samples


@pytest.mark.parametrize(
    "args",
    [
        ["--scenario", "stormy"],
        ["--scenario", "nominal", "--backend", "euler"],
        ["--scenario", "nominal", "--dt", "0"],
        ["--scenario", "nominal", "--dt", "-1"],
        ["--scenario", "nominal", "--duration", "0"],
        ["--scenario", "nominal", "--dt", "10", "--duration", "5"],
        ["--scenario", "nominal", "--gain", "1,2"],
        ["--scenario", "nominal", "--gain", "1,2,nan"],
        ["--scenario", "nominal", "--gain=a,b,c"],
    ],
)
def test_simulate_bad_input_exit_2_one_line(args, capsys):
    rc, out, err = _run(["simulate", *args], capsys)
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert out == ""


def test_simulate_divergence_exit_1(capsys):
    rc = main(
        [
            "simulate",
            "--scenario",
            "uncertain",
            GAIN,
            "--backend",
            "rk4",
            "--dt",
            "5",
            "--duration",
            "600",
        ]
    )
    cap = capsys.readouterr()
    assert rc == 3 and cap.err.startswith("warning: run diverged: simulation diverged")
    assert len(cap.err.strip().splitlines()) == 1 and "at t =" in cap.err
    assert "status: diverged at t =" in cap.out


@pytest.mark.slow
def test_runaway_paper_case1_gain_is_reported_not_passed_off(capsys):
    """The paper's case-1 gain as printed loops the vehicle: status
    unbounded on stderr and in the JSON, exit 3, the JSON still printed."""
    rc = main(["simulate", "--scenario", "nominal", "--gain=3.2742,-10.7198,-0.6806", "--backend",
               "rk4", "--duration", "60", "--json"])  # fmt: skip
    cap = capsys.readouterr()
    data = json.loads(cap.out)
    assert rc == 3 and data["status"] == "unbounded" and "at t =" in data["status_reason"]
    assert cap.err.startswith("warning: run unbounded:") and len(cap.err.splitlines()) == 1


@pytest.mark.slow
def test_settled_run_reports_status(capsys):
    rc = main(["simulate", "--scenario", "perturbed", GAIN, "--backend", "rk4", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert rc == 0 and data["status"] == "settled" and data["backend"] == "rk4"


@pytest.mark.parametrize("cmd", ["simulate", "codegen", "bench"])
def test_help(cmd, capsys):
    with pytest.raises(SystemExit) as exc:
        main([cmd, "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "usage: auvcas " + cmd in out
    if cmd == "simulate":
        assert "--gain=-3.04,23.5,15.3" in out


def test_codegen_json(tmp_path, capsys):
    rc = main(["codegen", "--out", str(tmp_path / "c"), GAIN, "--json"])
    data = json.loads(capsys.readouterr().out)
    assert rc == 0 and data["n_steps"] == 60000
    assert {"Makefile", "mission.c", "dynamics.c", "auvcas_cl.c"} <= set(data["files"])
    assert (tmp_path / "c" / "mission.c").exists()


def test_bench_bad_repeats(capsys):
    rc, _, err = _run(["bench", "--repeats", "0"], capsys)
    assert rc == 2 and len(err.strip().splitlines()) == 1


def test_gain_with_foftsmc_is_rejected(capsys):
    rc, _, err = _run(
        [
            "simulate",
            "--scenario",
            "nominal",
            "--controller",
            "foftsmc",
            "--gain",
            "1,2,3",
            "--duration",
            "1",
        ],
        capsys,
    )
    assert rc == 2
    assert "--gain applies to --controller hinf only" in err


def test_bench_against_a_folder_without_auvcas_is_one_line(capsys, tmp_path):
    rc, _, err = _run(["bench", "--against", str(tmp_path)], capsys)
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "auvcas/__init__.py" in err


@pytest.mark.slow
def test_bench_against_itself(capsys):
    """A/B of this checkout against itself: the same mission in both children, so the final
    depths are equal bit for bit (truth: identical code and inputs); the ratio is a timing
    and only checked to be positive and finite."""
    from pathlib import Path

    import auvcas

    root = Path(auvcas.__file__).resolve().parents[1]
    rc, out, _ = _run(["bench", "--against", str(root), "--repeats", "1", "--c-repeats", "1",
                       "--json"], capsys)  # fmt: skip
    d = json.loads(out)
    assert rc == 0 and d["z_end_this"] == d["z_end_other"] and 0 < d["ratio"] < np.inf


@pytest.mark.slow
def test_design_point_auto_is_the_trim_for_real_vehicles_and_the_origin_for_the_paper(capsys):
    """--design-point auto: remus100 (7 N buoyant, z_G != 0) regulates about its level trim
    -- the same run as scenario(design_point="trim") through the Python API, bit for bit --
    and settles; about the origin it holds a standing pitch and does not (paper-reading §3).
    The paper preset keeps the paper's law (origin): the same run as the default scenario."""
    from auvcas.model.presets import remus100

    rc, out, _ = _run(["simulate", "--vehicle", "remus100", "--scenario", "perturbed",
                       "--json"], capsys)  # fmt: skip
    d = json.loads(out)
    ref = simulate(scenario("perturbed", vehicle=remus100(), surge=remus100().nominal_speed,
                            design_point="trim"))  # fmt: skip
    assert rc == 0 and d["status"] == "settled"
    np.testing.assert_array_equal(d["final_state"], ref.x[-1])
    rc, out, _ = _run(["simulate", "--vehicle", "remus100", "--scenario", "perturbed",
                       "--design-point", "origin", "--json"], capsys)  # fmt: skip
    assert json.loads(out)["status"] != "settled"
    rc, out, _ = _run(["simulate", "--scenario", "perturbed", "--duration", "250", "--json"],
                      capsys)  # fmt: skip
    np.testing.assert_array_equal(
        json.loads(out)["final_state"], simulate(scenario("perturbed", duration=250.0)).x[-1]
    )


def test_open_loop_starts_from_rest(tmp_path):
    # truth: the help text's x0 = (0, 0, 0, z0) with z0 = 0 for the paper missions; the
    # first row of the written trajectory is the initial state
    import csv

    from auvcas.cli import main as cli_main

    out = tmp_path / "o"
    rc = cli_main(["simulate", "--controller", "open-loop", "--stern-profile", "0:0.05",
                   "--duration", "5", "--backend", "rk4", "--out", str(out)])  # fmt: skip
    assert rc == 0
    with open(out / "trajectory.csv", newline="") as fh:
        rows = csv.reader(fh)
        head = next(rows)
        first = dict(zip(head, (float(v) for v in next(rows)), strict=True))
    assert [first[k] for k in ("w", "q", "theta", "z")] == [0.0] * 4


def test_simulate_lqr_reports_its_loop_and_margins(capsys):
    # truth: Kalman's inequality |1 + L| >= 1 of any single-input LQR loop (peak |S| <= 1,
    # phase margin >= 60 deg), and the eigenvalues' signs
    from _cli import run_cli as run_inproc

    rc, out, err = run_inproc(
        ["simulate", "--controller", "lqr", "--vehicle", "remus100", "--duration", "5",
         "--backend", "rk4", "--json"],
        capsys,
    )  # fmt: skip
    assert rc == 0, err
    lqr = json.loads(out)["lqr"]
    assert lqr["stable"] and all(re < 0 for re, _ in lqr["closed_loop_eigenvalues"])
    assert lqr["margins"]["peak_S"] <= 1 + 1e-6
    assert lqr["margins"]["phase_margin_deg"] >= 60 - 1e-6
    assert lqr["margins"]["loop_break"].startswith("plant input")
