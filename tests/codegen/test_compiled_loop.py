"""Generated C (paper-reading, CasADi-style checks): warning-free, equal to the in-process Function,
cached by content hash, robust to corrupt caches and concurrent builds; the C mission project."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from auvcas.codegen import compiler as codegen
from auvcas.codegen import mission_lib as c_backend
from auvcas.control.hinf import HinfController
from auvcas.core.errors import CodegenError
from auvcas.core.paper import paper_gain
from auvcas.export.mission import write_mission_project
from auvcas.model.dynamics import model_family
from auvcas.model.speed import SpeedProfile
from auvcas.model.vehicle import vehicle_coefficients
from auvcas.sim.closed_loop import DIVERGED_LIMIT, build_closed_loop, step_trig
from auvcas.sim.scenarios import scenario
from auvcas.sim.simulation import simulate

pytestmark = pytest.mark.skipif(codegen.find_compiler() is None, reason="no C compiler")

K2 = paper_gain("perturbed")


@pytest.fixture(scope="module")
def closed_loop():
    return build_closed_loop(scenario("uncertain", gain=K2), HinfController(K2))


@pytest.fixture(scope="module")
def files(closed_loop):
    return c_backend.closed_loop_sources(
        closed_loop.step, closed_loop.output, DIVERGED_LIMIT, closed_loop.signals
    )


@pytest.mark.slow
@pytest.mark.parametrize("base", [codegen.CFLAGS, codegen.PORTABLE_CFLAGS])
def test_compiles_warning_free(files, tmp_path, base):
    flags = (*base, "-Wall", "-Wextra", "-Werror")
    lib = codegen.build_library(files, flags=flags, cache=tmp_path)
    assert lib.exists()


@pytest.mark.slow
def test_external_matches_in_process(closed_loop, tmp_path):
    import casadi as ca

    lib = codegen.build_library(
        c_backend.closed_loop_sources(
            closed_loop.step, closed_loop.output, DIVERGED_LIMIT, closed_loop.signals
        ),
        cache=tmp_path,
    )
    ext = ca.external("cl_step", str(lib))
    rng = np.random.default_rng(7)
    cl = closed_loop
    for _ in range(20):
        X = cl.X0 + rng.normal(scale=0.3, size=cl.n_x)
        t = rng.uniform(0, 600)
        U3 = rng.uniform(0.3, 3.0, size=3)
        args = (X, t, 0.01, rng.uniform(0, 8), U3, cl.pc, cl.pp, step_trig(t, 0.01))
        for a, b in zip(ext(*args), cl.step(*args), strict=True):
            a, b = np.asarray(a), np.asarray(b)
            # CasADi check_codegen standard: compiled vs VM to ~1e-12 relative
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-14)


@pytest.mark.slow
def test_cache_hit_does_not_compile(files, tmp_path, monkeypatch):
    lib = codegen.build_library(files, cache=tmp_path)
    mtime = lib.stat().st_mtime_ns

    def no_compile(*args, **kwargs):
        raise AssertionError("compiler called on a cache hit")

    monkeypatch.setattr(codegen.subprocess, "run", no_compile)
    assert codegen.build_library(files, cache=tmp_path) == lib
    assert lib.stat().st_mtime_ns == mtime
    # a different flag set is a different cache entry
    monkeypatch.undo()
    other = codegen.build_library(files, flags=("-O3", "-fPIC", "-shared"), cache=tmp_path)
    assert other != lib


@pytest.mark.slow
def test_native_flags_key_on_the_machine(files, tmp_path, monkeypatch):
    """-march=native libraries only run on their CPU kind: another machine id, another file;
    portable flags do not depend on it."""
    native = codegen.build_library(files, cache=tmp_path)
    portable = codegen.build_library(files, flags=codegen.PORTABLE_CFLAGS, cache=tmp_path)
    monkeypatch.setattr(codegen, "machine_id", lambda: "another cpu")
    assert codegen.build_library(files, cache=tmp_path) != native
    assert codegen.build_library(files, flags=codegen.PORTABLE_CFLAGS, cache=tmp_path) == portable


@pytest.mark.slow
def test_rejected_native_flags_fall_back_once(files, tmp_path, monkeypatch):
    """A compiler that rejects -march=native gets the portable flags; the rejection is
    remembered, so the next call is a cache hit that runs no compiler at all."""
    cc = codegen.find_compiler()
    fussy = tmp_path / "fussy-cc"
    fussy.write_text(
        "#!/bin/sh\n"
        'for a in "$@"; do [ "$a" = -march=native ] && echo "bad flag $a" >&2 && exit 1; done\n'
        f'exec {cc} "$@"\n'
    )
    fussy.chmod(0o755)
    cache = tmp_path / "cache"
    lib = codegen.build_library(files, compiler=str(fussy), cache=cache)
    info = json.loads(lib.with_suffix(".json").read_text())
    assert info["flags"] == list(codegen.PORTABLE_CFLAGS)
    assert len(list(cache.glob("*.rejected"))) == 1
    assert c_backend.CompiledMission.load(lib).n_x == 4

    def no_compile(*args, **kwargs):
        raise AssertionError("compiler called after the rejection was recorded")

    monkeypatch.setattr(codegen.subprocess, "run", no_compile)
    assert codegen.build_library(files, compiler=str(fussy), cache=cache) == lib


@pytest.mark.slow
@pytest.mark.parametrize("damage", ["truncate", "garbage", "sidecar", "no_sidecar"])
def test_corrupt_cache_is_rebuilt(files, tmp_path, damage):
    lib = codegen.build_library(files, cache=tmp_path)
    good = lib.read_bytes()
    meta = lib.with_suffix(".json")
    if damage == "truncate":
        lib.write_bytes(good[: len(good) // 3])
    elif damage == "garbage":
        lib.write_bytes(b"\0" * len(good))  # same size, wrong content
    elif damage == "sidecar":
        meta.write_text("{not json")
    else:
        meta.unlink()
    again = codegen.build_library(files, cache=tmp_path)
    assert again == lib
    info = json.loads(meta.read_text())
    assert info["size"] == again.stat().st_size == len(good)
    mission = c_backend.CompiledMission.load(again)  # loads: a valid shared library again
    assert mission.n_x == 4


@pytest.mark.slow
def test_concurrent_builds(files, tmp_path):
    """Two processes compiling the same library into one empty cache both succeed."""
    src = tmp_path / "files.json"
    src.write_text(json.dumps(files))
    cache = tmp_path / "cache"
    child = (
        "import json, sys; from pathlib import Path;"
        "from auvcas.codegen import mission_lib as c_backend, compiler as codegen;"
        "f = json.loads(Path(sys.argv[1]).read_text());"
        "p = codegen.build_library(f, cache=Path(sys.argv[2]));"
        "c_backend.CompiledMission.load(p); print(p)"
    )
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", child, str(src), str(cache)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(2)
    ]
    outs = [p.communicate(timeout=120) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    paths = {o[0].strip() for o in outs}
    assert len(paths) == 1
    left = sorted(x.name for x in cache.iterdir())
    assert len(left) == 2 and all(n.startswith("auvcas_") for n in left), left  # no temp files


def test_compile_error_is_codegen_error(tmp_path):
    with pytest.raises(CodegenError, match="compilation failed"):
        codegen.build_library({"bad.c": "this is not C"}, cache=tmp_path)


def test_cache_dir_env(monkeypatch, tmp_path):
    monkeypatch.setenv("AUVCAS_CACHE", str(tmp_path / "x"))
    assert codegen.cache_dir() == tmp_path / "x"
    monkeypatch.delenv("AUVCAS_CACHE")
    assert codegen.cache_dir() == Path.home() / ".cache" / "auvcas"


def test_generated_dynamics_equals_model(tmp_path):
    """dynamics.c (the model family, vehicle coefficients an input) vs the CasADi model."""
    import dataclasses

    import casadi as ca

    fam = model_family()
    lib = codegen.build_library(codegen.generate([fam.dynamics], "dynamics"), cache=tmp_path)
    ext = ca.external("dynamics", str(lib))
    rng = np.random.default_rng(11)
    paper = scenario("nominal").vehicle
    # every term of the family non-zero: cross-coupled mass matrix, drag, offsets
    full = dataclasses.replace(
        paper, mass=30.0, inertia_y=3.5, weight=294.0, buoyancy=300.0, Z_qdot=-1.9,
        M_wdot=-1.9, x_G=0.01, z_G=0.02, x_B=-0.005, z_B=0.0, Z_ww=-131.0, Z_qq=-0.6,
        M_ww=3.2, M_qq=-188.0,
    )  # fmt: skip
    for v in (paper, full):
        coef = vehicle_coefficients(v)
        for _ in range(20):
            x = rng.normal(scale=[0.3, 0.3, 0.5, 5.0])
            d, U = rng.uniform(-0.4, 0.4), rng.uniform(0.2, 3.0)
            a = np.asarray(ext(x, d, U, coef)).ravel()
            b = np.asarray(fam.dynamics(x, d, U, coef)).ravel()
            # compiled vs VM evaluation of one expression graph: round-off only
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("make") is None, reason="no make")
@pytest.mark.parametrize("speed", [None, SpeedProfile(((0.0, 1.5), (300.0, 2.5)))])
def test_mission_project_equals_python_rk4(tmp_path, speed):
    sc = scenario("nominal", gain=K2, speed=speed)
    proj = write_mission_project(tmp_path / "c", sc)
    for name in ("dynamics.c", "dynamics.h", "auvcas_cl.c", "auvcas_cl.h", "mission.c", "Makefile"):
        assert name in proj.files
    build = subprocess.run(
        ["make", "-C", str(proj.folder), "CFLAGS=-O2 -Wall -Wextra -Werror"],
        capture_output=True,
        text=True,
    )
    assert build.returncode == 0, build.stderr
    run = subprocess.run([str(proj.folder / "mission")], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    last = np.array([float(v) for v in run.stdout.strip().splitlines()[-1].split()])
    ref = simulate(sc, backend="rk4").x[-1]
    # printed with %.17g (exact); the standalone build differs from the VM only by round-off
    np.testing.assert_allclose(last, ref, rtol=1e-12, atol=1e-12)


def test_a_second_identical_publish_keeps_the_file(tmp_path):
    """Concurrent builds of one key publish identical bytes: the second keeps the first's
    file (same inode, so a process loading it is not refused with "replaced while it was
    being loaded"); different bytes (a corrupt file) are replaced."""
    from auvcas.codegen.compiler import _publish

    p = tmp_path / "auvcas_x.so"
    _publish(p, b"abc")
    ino = p.stat().st_ino
    _publish(p, b"abc")
    assert p.stat().st_ino == ino and p.read_bytes() == b"abc"
    _publish(p, b"abd")
    assert p.read_bytes() == b"abd" and p.stat().st_ino != ino
    assert sorted(x.name for x in tmp_path.iterdir()) == ["auvcas_x.so"]  # no temp files
