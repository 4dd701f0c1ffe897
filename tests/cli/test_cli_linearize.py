"""`auvcas linearize` as a user runs it (subprocess), and its bad-input behaviour."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "auvcas", *args], capture_output=True, text=True, timeout=120
    )


def test_help_lists_linearize():
    out = run_cli("--help")
    assert out.returncode == 0
    assert "linearize" in out.stdout


def test_linearize_json_matches_paper(paper_values):
    out = run_cli("linearize", "--surge", "2", "--method", "paper", "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert set(data) >= {"A", "B", "C", "surge", "point", "method"}
    np.testing.assert_allclose(data["A"], paper_values["linear_model_u2"]["A"], atol=5e-5)
    assert data["surge"] == 2.0 and data["point"] == [0.0, 0.0, 0.0] and data["method"] == "paper"


def test_linearize_text_output():
    out = run_cli("linearize", "--surge", "1.5", "--point", "0,0,0.1")
    assert out.returncode == 0, out.stderr
    assert "A =" in out.stdout and "B =" in out.stdout and "C =" in out.stdout


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--surge", "0"], "--surge"),
        (["--surge", "-1"], "--surge"),
        (["--surge", "nan"], "--surge"),
        (["--surge", "inf"], "--surge"),
        (["--surge", "2", "--point", "1,2"], "--point"),
        (["--surge", "2", "--point", "a,b,c"], "--point"),
        (["--surge", "2", "--method", "euler"], "--method"),
        (["--vehicle", "nope"], "--vehicle"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(args, fragment):
    out = run_cli("linearize", *args)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert fragment in lines[0]
    assert "Traceback" not in out.stderr


def test_surge_defaults_to_the_vehicles_nominal_speed():
    import json

    for vehicle, nominal in (("paper", 2.0), ("remus100", 1.5)):
        out = run_cli("linearize", "--vehicle", vehicle, "--json")
        assert out.returncode == 0, out.stderr
        data = json.loads(out.stdout)
        assert data["surge"] == nominal and data["vehicle"] == vehicle
