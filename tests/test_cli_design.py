"""`auvcas design` as a user runs it (subprocess): JSON keys, infeasible request, bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from auvcas import hinf_norm, lmi


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "auvcas", *args], capture_output=True, text=True, timeout=300
    )


def test_help_documents_defaults():
    out = run_cli("design", "--help")
    assert out.returncode == 0
    assert "--max-gain" in out.stdout and "20" in out.stdout and "guidance" in out.stdout


def test_design_json_keys_and_certificate(model):
    out = run_cli("design", "--scenario", "uncertain", "--surge", "1.5", "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert {"K", "alpha", "beta", "certificate"} <= set(data)
    cert = data["certificate"]
    assert {"closed_loop_hinf", "stable", "eigenvalues", "lmi_margin"} <= set(cert)
    assert cert["stable"] is True and data["beta"] > 0
    # Independent check of the printed gain: the guidance-coordinate loop at U = 1.5.
    plant = model.linearize(surge=1.5)
    K = np.array(data["K"])
    T = lmi.guidance_transform(3, 1.5)
    from auvcas.disturbance import DisturbanceModel

    d = DisturbanceModel()
    assert hinf_norm(plant.A + plant.B @ K @ T, d.Di, plant.C, d.Do) <= data["alpha"] * (1 + 1e-6)


def test_text_output():
    out = run_cli("design", "--scenario", "nominal")
    assert out.returncode == 0, out.stderr
    assert "K =" in out.stdout and "certificate: passed" in out.stdout


def test_infeasible_request_exits_1_naming_status():
    out = run_cli("design", "--scenario", "nominal", "--max-gain", "1e-9")
    assert out.returncode == 1
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert "status '" in lines[0] and "Traceback" not in out.stderr


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--scenario", "stormy"], "--scenario"),
        ([], "--scenario"),
        (["--scenario", "nominal", "--surge", "0"], "--surge"),
        (["--scenario", "nominal", "--max-gain", "nan"], "--max-gain"),
        (["--scenario", "nominal", "--decay-rate", "-1"], "decay_rate"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(args, fragment):
    out = run_cli("design", *args)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert fragment in lines[0] and "Traceback" not in out.stderr
