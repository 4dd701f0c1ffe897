"""The embeddable C99 controller (issue 14): flags, symbols, vectors, make test, SIL."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

import auvcas
from auvcas import codegen
from auvcas.embedded import ALLOWED_LIBM, STRICT_CFLAGS, CController, controller_sources
from auvcas.sampled import Realism, Sensors, reference_vectors, simulate_realistic
from auvcas.simulate import build_closed_loop

CC = codegen.find_compiler()
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler")


@pytest.fixture(scope="module")
def loop():
    sc = auvcas.scenario("nominal")
    return sc, build_closed_loop(sc)


@needs_cc
def test_strict_flags_and_symbols(loop, tmp_path):
    _, cl = loop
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
    from auvcas.foftsmc import FOFTSMC

    with pytest.raises(ValueError, match="H-inf law only, got FOFTSMC"):
        controller_sources(FOFTSMC(), cl.ctx, 10.0)
    with pytest.raises(ValueError, match="control rate must be"):
        controller_sources(cl.controller, cl.ctx, 0.0)
