"""`auvcas design` as a user runs it (subprocess): JSON keys, paper mode, sweep, failures.

Truth sources: closed loops rebuilt here from the printed K alone (numpy + the independent
auvcas.hinf_norm), the measured feasibility-solve numbers (docs/paper-reading.md), the
files the command writes, and the documented option ranges (out-of-range values run
in-process, Hypothesis-drawn).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from _cli import run_cli as run_in_process
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from auvcas import hinf_norm
from auvcas.model.disturbance import DisturbanceModel


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "auvcas", *args], capture_output=True, text=True, timeout=300
    )


def guidance_T(U: float) -> np.ndarray:
    return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0 / U, 0.0, 1.0]])


@pytest.mark.slow
def test_help_documents_defaults():
    out = run_cli("design", "--help")
    assert out.returncode == 0
    for text in ("--max-gain", "20", "guidance", "--effort-weight", "--feasibility-alpha"):
        assert text in out.stdout
    assert "--sweep" in out.stdout and "tradeoff.json" in out.stdout


@pytest.mark.slow
def test_design_json_states_its_system_and_both_loops(model):
    out = run_cli("design", "--scenario", "uncertain", "--surge", "1.5", "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert {"K", "alpha", "beta", "certificate", "system", "loops"} <= set(data)
    cert = data["certificate"]
    assert {"closed_loop_hinf", "stable", "eigenvalues", "lmi_margin", "loop"} <= set(cert)
    assert cert["stable"] is True and data["beta"] > 0 and cert["loop"] == "A + B K T"
    # Rebuild the certified system from K alone: u = K e, e = T x, z = [theta; rho u].
    plant = model.linearize(surge=1.5)
    K, T, rho = np.array(data["K"]), guidance_T(1.5), data["effort_weight"]
    d = DisturbanceModel()
    A_cl = plant.A + plant.B @ K @ T
    Cz = np.vstack([plant.C, rho * K @ T])
    Dzw = np.vstack([d.Do, np.zeros((1, 3))])
    sysd = data["system"]
    # 1e-12: the same matrices rebuilt (JSON keeps 17 significant digits)
    np.testing.assert_allclose(sysd["A_cl"], A_cl, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(sysd["C_z"], Cz, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(sysd["D_zw"], Dzw, atol=0)
    np.testing.assert_allclose(sysd["B_w"], d.Di, atol=0)
    assert hinf_norm(A_cl, d.Di, Cz, Dzw) <= data["alpha"] * (1 + 1e-6)  # certificate tol
    # Both loops, eigenvalues recomputed here (1e-9: rounding of eig)
    for key, M in (("A_plus_BKT", A_cl), ("A_plus_BK", plant.A + plant.B @ K)):
        got = np.array(data["loops"][key]["eigenvalues"]) @ np.array([1.0, 1j])
        np.testing.assert_allclose(
            np.sort_complex(got), np.sort_complex(np.linalg.eigvals(M)), atol=1e-9
        )
    # alpha split: feedthrough floor ||D_zw|| = W_u, dynamic part without D (independent)
    assert data["feedthrough_norm"] == pytest.approx(d.W_u, rel=1e-12)
    assert data["hinf_dynamic"] == pytest.approx(hinf_norm(A_cl, d.Di, Cz), rel=1e-8)


@pytest.mark.slow
def test_text_output():
    out = run_cli("design", "--scenario", "nominal")
    assert out.returncode == 0, out.stderr
    assert "K =" in out.stdout and "certificate: passed for A + B K T" in out.stdout
    assert "eigenvalues of A + B K T" in out.stdout and "eigenvalues of A + B K:" in out.stdout
    assert "feedthrough ||D_zw||" in out.stdout


@pytest.mark.slow
def test_feasibility_alpha_is_the_paper_mode(model):
    # The printed Theorem 3 solved for feasibility at the paper's alpha gives
    # K ~ (2.204, -1.005, 4.287) and max Re eig(A + B K T) = -0.446 (Clarabel; 3 decimals).
    out = run_cli("design", "--scenario", "perturbed", "--feasibility-alpha", "1.7463", "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["objective"] == "feasibility" and data["alpha"] == 1.7463
    assert data["effort_weight"] == 0.0 and data["max_gain"] is None
    K = np.array(data["K"])
    np.testing.assert_allclose(K.ravel(), [2.204, -1.005, 4.287], atol=1.5e-3)
    plant = model.linearize(surge=2.0)
    eig = np.linalg.eigvals(plant.A + plant.B @ K @ guidance_T(2.0))
    assert np.max(eig.real) == pytest.approx(-0.446, abs=1.5e-3)
    assert data["certificate"]["loop"] == "A + B K"  # the printed LMI certifies u = K x


@pytest.mark.slow
def test_alpha_slack_zero_is_the_minimiser():
    # Paper's output (rho = 0) and the minimiser itself: ||K|| on the bound, alpha ~ W_u.
    out = run_cli(
        "design", "--scenario", "perturbed", "--effort-weight", "0", "--alpha-slack", "0", "--json"
    )
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["alpha_slack"] is None and data["alpha_min"] is None
    assert data["certificate"]["gain_norm"] >= 0.95 * 20.0
    assert data["feedthrough_norm"] / data["alpha"] >= 0.99  # paper-reading


@pytest.mark.slow
def test_sweep_prints_table_and_writes_files(tmp_path):
    out = run_cli("design", "--sweep", "effort-weight=0:1:2", "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert any(line.lstrip().startswith("1*") and "uncertain" in line for line in lines)
    data = json.loads((tmp_path / "tradeoff.json").read_text())
    assert data["effort_weights"] == [0.0, 1.0] and data["default_effort_weight"] == 1.0
    assert len(data["rows"]) == 6
    assert (tmp_path / "tradeoff.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob("*.tmp*"))  # atomic writes leave no temporaries


@pytest.mark.slow
def test_infeasible_request_exits_1_naming_status():
    out = run_cli("design", "--scenario", "nominal", "--max-gain", "1e-9")
    assert out.returncode == 1
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert "status 'infeasible'" in lines[0] and "Traceback" not in out.stderr


@pytest.mark.slow
def test_low_speed_exits_1_with_named_status():
    out = run_cli("design", "--scenario", "perturbed", "--surge", "0.05")
    assert out.returncode == 1
    line = out.stderr.strip()
    assert line.startswith("error: ") and "status 'infeasible'" in line and "U^2" in line


@pytest.mark.slow
@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--scenario", "stormy"], "--scenario"),
        ([], "--scenario"),
        (["--scenario", "nominal", "--surge", "0"], "--surge"),
        (["--scenario", "nominal", "--max-gain", "nan"], "--max-gain"),
        (["--scenario", "nominal", "--decay-rate", "-1"], "decay_rate"),
        (["--scenario", "nominal", "--effort-weight", "-1"], "--effort-weight"),
        (["--scenario", "nominal", "--feasibility-alpha", "0"], "--feasibility-alpha"),
        (["--sweep", "effort-weight=1:0:3"], "--sweep"),
        (["--sweep", "rho=0:1:3"], "--sweep"),
        (["--sweep", "effort-weight=0:1:3", "--effort-weight", "1"], "--sweep"),
        (["--scenario", "nominal", "--out", "x"], "--out"),
        (["--scenario", "nominal", "--alpha-slack", "-1"], "--alpha-slack"),
        (["--sweep", "effort-weight=0:1:2", "--scenario", "nominal"], "--sweep"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(args, fragment):
    out = run_cli("design", *args)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert fragment in lines[0] and "Traceback" not in out.stderr


# ------------------------------------------------- LMI option ranges, checked before solving

#: Documented ranges of the flags (``auvcas design --help``; LMIOptions field docs).
FLAG_RANGES = {
    "--max-gain": (1e-12, 1e12),
    "--decay-rate": (0.0, 1e3),
    "--effort-weight": (0.0, 1e4),
    "--alpha-slack": (1e-9, 10.0),  # 0 is accepted: the minimiser itself
    "--feasibility-alpha": (1e-12, 1e12),
}


def _outside(lo: float, hi: float):
    return (
        st.floats(allow_nan=False, allow_infinity=True, max_value=lo, exclude_max=True)
        | st.floats(allow_nan=False, allow_infinity=True, min_value=hi, exclude_min=True)
        | st.just(math.nan)
    )


@pytest.mark.slow
@pytest.mark.parametrize(
    ("command", "flag"),
    [("design", f) for f in sorted(FLAG_RANGES)]
    + [("schedule", "--max-gain"), ("schedule", "--decay-rate")],
)
@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=st.data())
def test_out_of_range_lmi_option_is_one_line_exit_2_before_any_solve(command, flag, data, capsys):
    lo, hi = FLAG_RANGES[flag]
    value = data.draw(_outside(lo, hi).filter(lambda v: not (flag == "--alpha-slack" and v == 0)))
    args = [command, "--scenario", "perturbed", f"{flag}={value!r}"]
    rc, out, err = run_in_process(args, capsys)
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and out == "", err
    assert flag in lines[0] and f"[{lo:g}, {hi:g}]" in lines[0] and "Traceback" not in err


@pytest.mark.parametrize("command", ["design", "schedule"])
def test_max_gain_1e200_is_refused_not_an_overflow(command, capsys):
    # The first release: OverflowError in the solver set-up, (max_gain * s)^2.
    rc, out, err = run_in_process([command, "--scenario", "nominal", "--max-gain", "1e200"], capsys)
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "OverflowError" not in err
    assert "--max-gain" in err and "1e+200" in err


@pytest.mark.slow
def test_solver_failure_exits_1_saying_what_to_change(capsys):
    # --max-gain 1e12 is inside the range but too badly conditioned to solve: exit 1, the
    # solver status kept, the option and the range that solves named (no cvxpy API hint).
    rc, out, err = run_in_process(["design", "--scenario", "nominal", "--max-gain", "1e12"], capsys)
    lines = err.strip().splitlines()
    assert rc == 1 and len(lines) == 1 and lines[0].startswith("error: ")
    assert "status 'solver_error'" in lines[0] and "verbose=True" not in lines[0]
    assert "max_gain = 1e+12" in lines[0] and "here max_gain <=" in lines[0]


def test_design_reports_loop_margins_at_the_plant_input(capsys):
    # truth: |S|, |T| and |S - 1/2| of L(jw) = -K T (jw I - A)^-1 B on a numpy grid built from
    # the JSON's K, T and the plant linearised here (no python-control, no Hamiltonian)
    from _cli import run_cli as run_inproc

    from auvcas.model.dynamics import DivingPlaneModel
    from auvcas.model.presets import remus100

    rc, out, err = run_inproc(
        ["design", "--scenario", "perturbed", "--vehicle", "remus100", "--json"], capsys
    )
    assert rc == 0, err
    data = json.loads(out)
    m = data["margins"]
    assert m["loop_break"].startswith("plant input") and m["loop"] == "A + B K T"
    assert data["vehicle"] == "remus100" and data["point"] == [0.0, 0.0, 0.0]
    A = np.array(data["system"]["A_cl"])  # A + B K T
    Kx = np.array(data["K"]) @ np.array(data["T"])
    plant = DivingPlaneModel(remus100()).linearize(surge=1.5)
    np.testing.assert_allclose(A, plant.A + plant.B @ Kx, atol=1e-10)
    w = np.logspace(-3, 3, 30001)
    M = 1j * w[:, None, None] * np.eye(3) - plant.A
    L = -(Kx @ np.linalg.solve(M, np.broadcast_to(plant.B, (len(w), 3, 1))))[:, 0, 0]
    S = 1 / (1 + L)
    # 5000 points per decade: a smooth peak is resolved to ~1e-7 relative; 1e-5 is safe
    assert m["peak_S"] == pytest.approx(np.abs(S).max(), rel=1e-5)
    assert m["peak_T"] == pytest.approx(np.abs(1 - S).max(), rel=1e-5)
    assert m["disk_margin"] == pytest.approx(1 / np.abs(S - 0.5).max(), rel=1e-5)
    rc, text, err = run_inproc(["design", "--scenario", "nominal", "--vehicle", "remus100"], capsys)
    assert rc == 0 and "at the plant input (stern-plane angle delta)" in text
    assert text.startswith("remus100, scenario nominal, surge U = 1.5 m/s")


@pytest.mark.slow
def test_reliable_json_holds_at_lambda_min_rebuilt_from_k(model):
    # Truth: the loop A + lambda_min B K T rebuilt here from the printed K, its norm by the
    # independent Hamiltonian method; it must be within the printed alpha (certificate rtol).
    out = run_cli(
        "design", "--scenario", "nominal", "--reliable", "--effectiveness-min", "0.4", "--json"
    )
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["lambda_min"] == 0.4 and data["vehicle"] == "paper" and data["passed"]
    plant = model.linearize(surge=data["surge"])
    K, T, rho = np.array(data["K"]), guidance_T(data["surge"]), data["options"]["effort_weight"]
    B = np.asarray(plant.B)
    Acl = plant.A + 0.4 * B @ K @ T
    Cz = np.vstack([plant.C, rho * K @ T])
    assert hinf_norm(Acl, B, Cz, np.zeros((2, 1))) <= data["alpha"] * (1 + 1e-6)
    assert set(data["cost"]) == {"lambda_min", "nominal", "reliable"}


@pytest.mark.slow
def test_reliable_bad_effectiveness_min_exits_2():
    out = run_cli("design", "--scenario", "nominal", "--reliable", "--effectiveness-min", "2")
    assert out.returncode == 2 and "error: --effectiveness-min" in out.stderr
    out = run_cli("design", "--scenario", "nominal", "--effectiveness-min", "0.5")
    assert out.returncode == 2 and "--reliable" in out.stderr
