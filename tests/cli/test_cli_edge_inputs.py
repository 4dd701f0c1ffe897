"""Regression tests of the edge inputs: no traceback, hang or silent NaN at the edges.

Each test fails on the first release: extreme numbers gave OverflowError / MemoryError /
endless runs, a NaN command became the stern limit, a closed stdout gave a traceback,
CVODES failures printed two lines, FOFTSMC runs grew a module table without bound."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import auvcas
from auvcas.cli import main
from auvcas.cli._common import finite, positive, speed_profile, vector3
from auvcas.sim.closed_loop import (
    MAX_STEPS,
    DivergenceError,
    build_closed_loop,
    scenario_controller,
)
from auvcas.sim.scenarios import scenario
from auvcas.sim.simulation import simulate


@pytest.mark.parametrize(
    "args",
    [
        ["simulate", "--duration", "1e308"],
        ["simulate", "--dt", "1e-9"],
        ["simulate", "--dt", "1e-308", "--duration", "1e-300"],
        ["simulate", "--dt", "5e-324"],
        ["codegen", "--out", "OUT", "--dt", "1e-300"],
        ["reproduce", "--out", "OUT", "--dt", "1e-9"],
    ],
)
def test_extreme_step_counts_are_a_one_line_error_naming_the_options(args, tmp_path, capsys):
    args = [str(tmp_path / "o") if a == "OUT" else a for a in args]
    rc = main(args)
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1
    assert "--dt" in err and "--duration" in err and f"{MAX_STEPS:.0e}" in err
    assert not (tmp_path / "o").exists()  # nothing written, nothing lost


@pytest.mark.slow
def test_nan_command_is_a_divergence_not_the_stern_limit():
    """K e = inf - inf: the old loop clipped NaN to -25 deg and reported success."""
    sc = scenario("nominal", gain=(1e308, -1e308, 0.0), x0=(5.0, 5.0, 0.0, 0.0), duration=1.0)
    for backend in ("rk4", "c"):
        with pytest.raises(DivergenceError) as exc:
            simulate(sc, backend=backend)
        assert exc.value.time == 0.0  # the very first command is NaN
    law = auvcas.HinfController((1.0, 1.0, 1.0)).law()
    p = auvcas.HinfController((1.0, 1.0, 1.0)).parameters(
        build_closed_loop(sc, scenario_controller(sc)).ctx
    )
    d = float(law(0.0, [math.nan, 0, 0, 0], np.zeros((0, 1)), 1.0, 2.0, p)[0])
    assert math.isnan(d)  # saturate keeps NaN


@pytest.mark.slow
def test_cvodes_failure_is_one_line_with_time_and_flag(capsys):
    rc = main(["simulate", "--gain", "1e308,1e308,1e308", "--backend", "cvodes",
               "--duration", "1"])  # fmt: skip
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert rc == 1 and len(lines) == 1, err
    assert "at t = " in lines[0] and "CV_TOO_MUCH_WORK" in lines[0]


@pytest.mark.slow
def test_closed_stdout_is_a_clean_error():
    run = subprocess.run(
        f"{sys.executable} -m auvcas simulate --duration 2 --backend rk4 --json >&-",
        shell=True, capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert "standard output is closed" in run.stderr


@pytest.mark.slow
def test_broken_pipe_is_quiet():
    proc = subprocess.Popen(
        [sys.executable, "-m", "auvcas", "vehicles", "--json"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )  # fmt: skip
    proc.stdout.close()  # the reader goes away before the command writes
    err = proc.stderr.read().decode()
    proc.wait(timeout=60)
    assert "Traceback" not in err and "BrokenPipe" not in err
    assert proc.returncode in (0, 141)


def test_foftsmc_runs_do_not_grow_caches():
    from auvcas.sim.closed_loop import _GRAPHS

    sc = scenario("perturbed", duration=0.2)
    simulate(sc, auvcas.FOFTSMC(), backend="rk4")
    before = len(_GRAPHS)
    for k in range(25):
        simulate(sc, auvcas.FOFTSMC(k1=1.0 + k / 10), backend="rk4")  # new instances
    assert len(_GRAPHS) == before  # one graph per law, keyed by value (was: one per call)
    assert _GRAPHS.maxsize <= 64  # and bounded


def test_graph_cache_is_bounded_and_clearable():
    from auvcas.core._memo import Memo

    m = Memo("test", maxsize=3)
    for i in range(10):
        assert m.get(i, lambda i=i: i * i) == i * i
    assert len(m) == 3 and m.get(9, lambda: -1) == 81  # kept the most recent
    assert auvcas.clear_caches()["test"] == 3 and len(m) == 0


# ---------------------------------------------------------------- fuzzing (Hypothesis)
_any_float = st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True)
_texts = st.one_of(
    st.text(max_size=25),
    _any_float.map(repr),
    st.lists(_any_float.map(repr), max_size=4).map(",".join),
)


@pytest.mark.slow
@settings(max_examples=60, deadline=None)
@given(_texts)
def test_cli_number_parsers_accept_or_give_one_line(text):
    import argparse

    for parse, check in (
        (positive, lambda v: math.isfinite(v) and v > 0),
        (finite, math.isfinite),
        (vector3, lambda v: len(v) == 3 and all(map(math.isfinite, v))),
        (speed_profile, lambda v: all(u > 0 and math.isfinite(u) for u in v.speeds)),
    ):
        try:
            value = parse(text)
        except argparse.ArgumentTypeError as exc:
            assert "\n" not in str(exc)
        else:
            assert check(value)


@pytest.mark.slow
@settings(max_examples=40, deadline=None)
@given(_any_float, _any_float)
def test_simulate_cli_with_any_dt_and_duration_never_tracebacks(dt, duration):
    """Any float for --dt/--duration: exit 2 with one line, or a valid short run.

    In-process through ``auvcas.cli.main`` (an exception escaping it is what would be a
    traceback); argparse's exit is a SystemExit with status 2.  The console entry point
    itself is covered by the subprocess test below.
    """
    import contextlib
    import io

    if math.isfinite(dt) and math.isfinite(duration) and 0 < dt <= duration:
        duration = min(duration, 2.0)  # keep the valid runs short
        dt = max(dt, duration / 2000)
    argv = ["simulate", "--backend", "rk4", f"--dt={dt!r}", f"--duration={duration!r}", "--json"]
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except SystemExit as exc:
            rc = exc.code
    if rc == 0:
        # a bounded run (exit 0): settled, not settled or a fin limit cycle
        assert json.loads(out.getvalue())["status"] in ("settled", "not settled", "limit cycle")
    else:
        assert rc in (2, 3) and len(err.getvalue().strip().splitlines()) == 1, err.getvalue()


def test_simulate_entry_point_bad_dt_is_one_line():
    out = subprocess.run([sys.executable, "-m", "auvcas", "simulate", "--dt=nan"],
                         capture_output=True, text=True, check=False, timeout=120)  # fmt: skip
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(["mass", "inertia_y", "Z_uw", "M_uuds", "stern_limit", "x_G", "Z_ww"]),
       _any_float)  # fmt: skip
def test_vehicle_validator_accepts_only_physical_vehicles(field, value):
    import dataclasses

    try:
        v = dataclasses.replace(auvcas.paper_vehicle(), **{field: value})
    except ValueError as exc:
        assert "\n" not in str(exc) and field in str(exc) or "mass matrix" in str(exc)
        return
    assert math.isfinite(getattr(v, field))
    assert v.mass > 0 and v.inertia_y > 0 and v.stern_limit > 0
    assert np.all(np.isfinite(auvcas.DivingPlaneModel(v).linearize(2.0).A))


@settings(max_examples=40, deadline=None)
@given(_any_float, st.sampled_from(["surge", "duration"]))
def test_scenario_validator(value, field):
    try:
        sc = scenario("nominal", **{field: value})
    except ValueError as exc:
        assert "\n" not in str(exc) and field in str(exc)
        return
    assert math.isfinite(getattr(sc, field)) and getattr(sc, field) > 0
