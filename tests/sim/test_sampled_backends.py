"""The sampled-data loop on every backend: c and cvodes against rk4.

Truth sources: the rk4 sampled loop (CasADi ``mapaccum`` of ``plant_step``, tested in
tests/test_sampled.py against the continuous loop and closed forms) for the ``c`` backend,
which runs the same RK4 arithmetic in generated C (only contraction/round-off differ), and
for ``cvodes``, an independent integrator (CVODES, rtol 1e-10); rk4's numpy divergence
check for the C loop's divergence index; the noise table of :class:`Sensors` for the
measurements every backend must read.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import auvcas
from auvcas.cli import main
from auvcas.codegen import compiler as codegen
from auvcas.core.paper import paper_gain
from auvcas.export.embedded import CController
from auvcas.model.actuator import Actuator, Fault
from auvcas.model.speed import SpeedProfile
from auvcas.sim.closed_loop import DivergenceError, build_closed_loop, scenario_controller
from auvcas.sim.sampled import Realism, SampledResult, Sensors, simulate_realistic

needs_cc = pytest.mark.skipif(codegen.find_compiler() is None, reason="no C compiler")

#: A speed ramp whose middle knot (13.333 s) lies between samples and between dt steps, so
#: that CVODES splits a period there; 40 s at dt = 0.01 s, 10 Hz control.
RAMP = SpeedProfile(((0.0, 1.8), (13.333, 2.0), (40.0, 2.3)))

REALISMS = {
    "zoh": Realism(control_rate=10.0),
    "servo": Realism(control_rate=10.0, actuator=Actuator()),
    # fault inside a control period (15.05 s) and on the dt grid
    "stuck": Realism(control_rate=10.0, actuator=Actuator(fault=Fault(kind="stuck", time=15.05))),
    "noisy": Realism(control_rate=10.0, actuator=Actuator(), sensors=Sensors(seed=3)),
}


@pytest.fixture(scope="module")
def sc():
    # the default (LMI-designed) gain: the paper's Case-2 gain at 10 Hz on this ramp
    # amplifies round-off ~1e6-fold in 10 s (c vs rk4 5e-9 rad in delta at 40 s), too
    # close to the sampled loop's margin to compare backends on
    sc = auvcas.scenario("perturbed", duration=40.0)
    return dataclasses.replace(sc, speed=RAMP)


@pytest.fixture(scope="module")
def rk4_runs(sc):
    return {k: simulate_realistic(sc, realism=r, backend="rk4") for k, r in REALISMS.items()}


def _noise_is_the_table(res: SampledResult, sensors: Sensors | None) -> None:
    k = np.round(res.t_sample / res.dt).astype(int)
    table = np.zeros((k.size, 4)) if sensors is None else sensors.table(k.size)
    # y_k = x(t_k) + table_k, the same floating-point sum on every backend: exact
    np.testing.assert_array_equal(res.y_sample, res.x[k] + table)


@pytest.mark.slow
@needs_cc
@pytest.mark.parametrize("name", list(REALISMS))
def test_c_equals_rk4(sc, rk4_runs, name):
    real = REALISMS[name]
    res = simulate_realistic(sc, realism=real, backend="c")
    ref = rk4_runs[name]
    assert isinstance(res, SampledResult) and res.backend == "c" and ref.backend == "rk4"
    # same RK4 arithmetic in C: only FMA contraction and round-off differ (measured
    # 1e-16 .. 4e-16 m in z, <= 4e-16 rad in delta); 1e-9 is the continuous loop's
    # c-vs-rk4 bound
    assert np.abs(res.z - ref.z).max() <= 1e-9
    assert np.abs(res.delta - ref.delta).max() <= 1e-9  # fin angle / held command [rad]
    _noise_is_the_table(res, real.sensors)
    np.testing.assert_array_equal(res.t_sample, ref.t_sample)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(REALISMS))
def test_cvodes_agrees_with_rk4(sc, rk4_runs, name):
    real = REALISMS[name]
    res = simulate_realistic(sc, realism=real, backend="cvodes")
    ref = rk4_runs[name]
    assert res.backend == "cvodes"
    # RK4 at dt = 0.01 s errs ~1e-9 m on the smooth loop and ~3e-6 m where the servo's rate
    # limit (a kink in the RHS) switches inside a step (measured: zoh 8e-10, servo, stuck,
    # noisy 2.9e-6 m); CVODES ~1e-10 relative.  1e-4 m is the backends' documented tolerance
    assert np.abs(res.z - ref.z).max() <= 1e-4
    _noise_is_the_table(res, real.sensors)
    if name == "stuck":  # the fin holds its angle from the fault on, on both backends
        k = np.searchsorted(res.t, 15.05 + 1e-9)
        assert np.ptp(res.delta[k:]) == 0.0 and np.ptp(ref.delta[k:]) == 0.0


@pytest.mark.slow
@needs_cc
@pytest.mark.parametrize("backend", ["c", "cvodes"])
def test_c_sil_on_every_backend(sc, backend):
    # software in the loop: the compiled C controller as the sampler on the c and cvodes
    # plants; truth: the Python sampled-data controller on the same plant backend.  The
    # two controllers agree to round-off (measured here: commands 4e-16 rad on c, 1e-14
    # rad on cvodes, whose adaptive steps carry it; depth 2e-16 and 8e-15 m); 1e-10 m
    # leaves four orders of magnitude for the loop's amplification of round-off
    real = REALISMS["servo"]
    cl = build_closed_loop(sc, scenario_controller(sc))
    sil = CController(cl.controller, cl.ctx, real.control_rate)
    res = simulate_realistic(sc, realism=real, backend=backend, sampler=sil)
    ref = simulate_realistic(sc, realism=real, backend=backend)
    assert res.backend == backend
    assert np.abs(res.z - ref.z).max() <= 1e-10


@needs_cc
@pytest.mark.parametrize(
    ("rate", "dt", "act", "inside"),
    [(0.2, 5.0, None, False), (0.5, 1.0, Actuator(), True)],
    ids=["at-sample", "mid-period"],
)
def test_c_divergence_is_reported_like_rk4(rate, dt, act, inside):
    # RK4 with dt = 1..5 s is unstable for this plant; the rk4 backend's numpy check finds
    # the first bad sample (the truth), the C loop stops at it itself.  mid-period: the
    # first bad sample (17 s) lies inside a 2-s control period
    sc = auvcas.scenario("uncertain", gain=paper_gain("perturbed"))
    real = Realism(control_rate=rate, actuator=act)
    with pytest.raises(DivergenceError) as ref:
        simulate_realistic(sc, realism=real, backend="rk4", dt=dt)
    with pytest.raises(DivergenceError) as got:
        simulate_realistic(sc, realism=real, backend="c", dt=dt)
    assert str(got.value) == str(ref.value) and got.value.time == ref.value.time
    assert (ref.value.time % (1.0 / rate) != 0.0) == inside


@pytest.mark.slow
def test_cvodes_failure_is_one_line():
    # an initial heave of 1e150 m/s overflows the model: CVODES gives up; the message is
    # the continuous backend's one line with the time and the flag
    sc = auvcas.scenario("nominal", x0=(1e150, 0.0, 0.0, 0.0), duration=1.0)
    with pytest.raises(auvcas.SimulationError) as exc:
        simulate_realistic(sc, realism=Realism(control_rate=10.0), backend="cvodes")
    msg = str(exc.value)
    assert len(msg.splitlines()) == 1 and msg.startswith("CVODES failed at t = ")
    assert "CV_TOO_MUCH_WORK" in msg


def test_no_compiler_falls_back_to_rk4(sc, monkeypatch, rk4_runs):
    monkeypatch.setenv("CC", "/nonexistent/cc")
    with pytest.warns(RuntimeWarning, match="falling back to the rk4 backend"):
        res = simulate_realistic(sc, realism=REALISMS["zoh"], backend="c")
    assert res.backend == "rk4"
    np.testing.assert_array_equal(res.x, rk4_runs["zoh"].x)  # the same computation


def test_unknown_backend():
    with pytest.raises(ValueError, match="unknown backend 'euler'"):
        simulate_realistic(auvcas.scenario("nominal"), realism=Realism(control_rate=10.0),
                           backend="euler")  # fmt: skip


@needs_cc
def test_cli_control_rate_runs_on_c(capsys):
    argv = ["simulate", "--duration", "30", "--control-rate", "10", "--backend", "c"]
    rc = main([*argv, "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["backend"] == "c" and "10 Hz" in out["realism"]
    res = simulate_realistic(auvcas.scenario("nominal", duration=30.0),
                             realism=Realism(control_rate=10.0), backend="c")  # fmt: skip
    # the same computation on both sides: equal to the last bit of the JSON (17 digits)
    np.testing.assert_array_equal(out["final_state"], res.x[-1])
    assert main(argv) == 0
    assert "backend c\n" in capsys.readouterr().out
