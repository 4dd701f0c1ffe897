"""scripts/surge_sweep.py and scripts/compare_backends.py run headless in a temporary folder;
the numbers they write are checked against independent computations in this process."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import auvcas
from auvcas.codegen.compiler import find_compiler
from auvcas.model.disturbance import DisturbanceModel

#: Whole-study tests (notebooks, scripts, full reproductions): the slow suite.
pytestmark = pytest.mark.slow

SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"
PNG = b"\x89PNG\r\n\x1a\n"


def _run(script: str, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run(
        [sys.executable, str(SCRIPTS / script), *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.mark.parametrize("script", ["surge_sweep.py", "compare_backends.py"])
def test_help_and_bad_argument(script, tmp_path):
    run = _run(script, "--help", cwd=tmp_path)
    assert run.returncode == 0 and "--out" in run.stdout
    bad = _run(
        script, "--dt" if script == "compare_backends.py" else "--surges", "-1", cwd=tmp_path
    )
    assert bad.returncode == 2
    assert len(bad.stderr.strip().splitlines()) == 1 and "Traceback" not in bad.stderr


def test_surge_sweep_script(tmp_path):
    run = _run("surge_sweep.py", "--surges", "0.05,1,2", "--out", "out", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    out = tmp_path / "out"
    for name in ("surge_sweep_plant.png", "surge_sweep_design.png"):
        assert (out / name).read_bytes()[:8] == PNG
    data = json.loads((out / "surge_sweep.json").read_text())
    rows = data["rows"]
    assert [r["surge"] for r in rows] == [0.05, 1.0, 2.0]
    assert rows[0]["status"] != "optimal" and rows[0]["K"] is None
    assert "solver_error" in run.stdout or "infeasible" in run.stdout
    dist = DisturbanceModel()
    C = np.array([[0.0, 0.0, 1.0]])
    for r in rows[1:]:
        U = r["surge"]
        A, B, K = np.array(r["A"]), np.array(r["B"]).reshape(3, 1), np.array(r["K"]).reshape(1, 3)
        # A11 = Z_w U / (m - Z_wdot): A / U is the same at every speed (Eq. 2)
        assert A[0, 0] / U == pytest.approx(rows[1]["A"][0][0] / rows[1]["surge"], rel=1e-12)
        # independent closed loop: e = (w, q, theta - w/U) written out by hand (Theorem 1)
        T = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0 / U, 0.0, 1.0]])
        # performance output z = [theta; rho delta], delta = K T x (auvcas.design.policy default)
        rho = r["effort_weight"]
        Cz, Dzw = np.vstack([C, rho * K @ T]), np.vstack([dist.Do, np.zeros((1, 3))])
        norm = auvcas.hinf_norm(A + B @ K @ T, dist.Di, Cz, Dzw)
        assert norm <= r["alpha"] * (1 + 1e-6)  # certified bound (certificate tolerance)
        assert norm == pytest.approx(r["certified_hinf"], rel=1e-8)  # same norm, other coords
        assert r["gain_norm"] <= data["max_gain"] * (1 + 1e-6)


@pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
def test_compare_backends_script(tmp_path):
    run = _run(
        "compare_backends.py", "--duration", "30", "--repeats", "1", "--out", "o", cwd=tmp_path
    )
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "o" / "compare_backends.png").read_bytes()[:8] == PNG
    data = json.loads((tmp_path / "o" / "compare_backends.json").read_text())
    assert set(data["runs"]) == {"c", "rk4", "cvodes"}
    assert data["max_abs_diff"]["c-rk4"] <= 1e-9  # paper-reading
    assert data["max_depth_diff"]["rk4-cvodes"] <= 1e-4  # paper-reading
    assert all(len(r["times_s"]) == 1 for r in data["runs"].values())
    # Truth: this process simulates the same 30-s mission; RK4 is deterministic
    ref = auvcas.simulate(auvcas.scenario("perturbed"), backend="rk4", duration=30.0)
    np.testing.assert_allclose(data["runs"]["rk4"]["final_state"], ref.x[-1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(data["runs"]["c"]["final_state"], ref.x[-1], rtol=0, atol=1e-9)
    assert "c-rk4" in run.stdout
