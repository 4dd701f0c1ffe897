"""`auvcas linearize` as a user runs it (subprocess), and its bad-input behaviour."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from _cli import run_cli as _run_inproc


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "auvcas", *args], capture_output=True, text=True, timeout=120
    )


@pytest.mark.slow
def test_help_lists_linearize():
    out = run_cli("--help")
    assert out.returncode == 0
    assert "linearize" in out.stdout


@pytest.mark.slow
def test_linearize_json_matches_paper(paper_values):
    out = run_cli("linearize", "--surge", "2", "--method", "paper", "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert set(data) >= {"A", "B", "C", "surge", "point", "method"}
    np.testing.assert_allclose(data["A"], paper_values["linear_model_u2"]["A"], atol=5e-5)
    assert data["surge"] == 2.0 and data["point"] == [0.0, 0.0, 0.0] and data["method"] == "paper"


@pytest.mark.slow
def test_linearize_text_output():
    out = run_cli("linearize", "--surge", "1.5", "--point", "0,0,0.1")
    assert out.returncode == 0, out.stderr
    assert "A =" in out.stdout and "B =" in out.stdout and "C =" in out.stdout


@pytest.mark.slow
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


@pytest.mark.slow
def test_surge_defaults_to_the_vehicles_nominal_speed():
    import json

    for vehicle, nominal in (("paper", 2.0), ("remus100", 1.5)):
        out = run_cli("linearize", "--vehicle", vehicle, "--json")
        assert out.returncode == 0, out.stderr
        data = json.loads(out.stdout)
        assert data["surge"] == nominal and data["vehicle"] == vehicle


class _Out:
    def __init__(self, rc, out, err):
        self.returncode, self.stdout, self.stderr = rc, out, err


def _inproc(argv, capsys) -> _Out:
    """``auvcas argv`` in-process (no interpreter start-up per call)."""
    return _Out(*_run_inproc(argv, capsys))


def test_linearize_at_trim_names_vehicle_point_and_eigenvalues(capsys):
    # truth: the trim from an independent fsolve on the hand-written Prestero equations
    # (tests/_prestero.py) and the eigenvalues of the printed A by numpy
    import math

    from _prestero import prestero_rhs
    from scipy.optimize import fsolve

    from auvcas.model.presets import remus100

    v = remus100()
    out = _inproc(
        ["linearize", "--vehicle", "remus100", "--at", "trim", "--surge", "1.5,2", "--json"], capsys
    )
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["vehicle"] == "remus100" and len(data["plants"]) == 2
    for rec, U in zip(data["plants"], (1.5, 2.0), strict=True):
        th, d = fsolve(
            lambda y, U=U: prestero_rhs(v, U, np.array([U * math.tan(y[0]), 0, y[0], 0]), y[1])[:2],
            [-0.05, -0.1],
            xtol=1e-13,
        )
        # fsolve at xtol 1e-13 on a 2x2 system: 1e-9 is far above round-off
        np.testing.assert_allclose(rec["point"], [U * math.tan(th), 0.0, th], atol=1e-9)
        assert rec["delta0"] == pytest.approx(d, abs=1e-9)
        assert rec["surge"] == U and rec["at"] == "trim"
        eig = np.linalg.eigvals(np.array(rec["A"]))
        got = np.array([complex(*p) for p in rec["eigenvalues"]])
        assert np.sort_complex(got) == pytest.approx(np.sort_complex(eig), abs=1e-12)
    text = _inproc(["linearize", "--vehicle", "remus100", "--at", "trim", "--surge", "1.5"], capsys)
    assert text.returncode == 0, text.stderr
    first = text.stdout.splitlines()[0]
    assert "remus100" in first and "U = 1.5 m/s" in first and "trim" in first
    assert "theta0 = -0.04545 rad" in first  # 4 digits of th above (fsolve: -0.045453)
    assert "open-loop eigenvalues of A [1/s]" in text.stdout


def test_negative_point_with_equals_and_hint_without(capsys):
    ok = _inproc(["linearize", "--point=-0.068,0,-0.046", "--json"], capsys)
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)["point"] == [-0.068, 0.0, -0.046]
    bad = _inproc(["linearize", "--point", "-0.068,0,-0.046"], capsys)
    assert bad.returncode == 2
    assert "--point=VALUE" in bad.stderr and len(bad.stderr.strip().splitlines()) == 1


def test_trim_without_stern_authority_exits_1(capsys):
    out = _inproc(["linearize", "--vehicle", "remus100", "--at", "trim", "--surge", "1"], capsys)
    assert out.returncode == 1 and out.stderr.startswith("error: no trim within the stern limit")


def test_vehicles_summarises_a_user_file(tmp_path, capsys):
    # truth: the file is the template (REMUS 100 values) renamed, so its numbers equal the
    # remus100 preset's summary, computed in-process
    from auvcas.model.presets import preset_summary, remus100

    tpl = _inproc(["vehicles", "--template"], capsys).stdout
    f = tmp_path / "payload.toml"
    f.write_text(tpl.replace('name = "remus100"', 'name = "payload"'))
    out = _inproc(["vehicles", "--vehicle", str(f), "--json"], capsys)
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout)["vehicle"]
    ref = preset_summary(remus100())
    assert got["name"] == "payload"
    assert got["mass"] == pytest.approx(ref["mass"], rel=1e-12)
    assert got["trim"]["delta"] == pytest.approx(ref["trim"]["delta"], rel=1e-9)
    text = _inproc(["vehicles", "--vehicle", str(f)], capsys)
    assert text.returncode == 0 and text.stdout.startswith("payload:")
