"""``hinf-ftc``: accommodation equals the reliable-gain loop; abort and ascent; detection.

Truth sources: a switching sampler written out here (nominal PythonSampler before the
switch time, reliable PythonSampler after it, no detector) and the plain reliable-gain
sampler fed the recorded measurements, compared bit for bit; the injected fault's kind and
time; a fault-free noisy run against the calibrated threshold (seeded: it is one draw at
the calibrated rate, not a statistical test).
"""

from __future__ import annotations

import numpy as np
import pytest

from auvcas.campaign.fault_detection import calibrate
from auvcas.control.hinf import HinfController
from auvcas.design.reliable import design_reliable
from auvcas.faults.detector import DetectorSettings, FaultDetector
from auvcas.faults.ftc import simulate_ftc
from auvcas.faults.residual import ParityResidual, residual_series
from auvcas.model.actuator import Actuator, Fault
from auvcas.sim.closed_loop import build_closed_loop
from auvcas.sim.sampled import Realism, Sensors, python_sampler, simulate_realistic
from auvcas.sim.scenarios import resolve_gain, scenario

#: A detector that alarms on any residual above ~1 sigma0 for 1 s: it switches early and
#: surely, which is what the bit-for-bit test needs (not a calibrated setting).
EAGER = DetectorSettings(sigma0=0.0125, threshold=1.5, window=10, isolation=20, arm_time=30.0)


@pytest.fixture(scope="module")
def mission():
    sc = scenario("nominal", duration=240.0)
    K_rel = design_reliable("nominal", sc.plant).K.ravel()
    return sc, K_rel


class _Switch:
    """Nominal gain before ``t_s``, reliable gain from ``t_s`` on: the accommodated loop."""

    def __init__(self, nominal, reliable, t_s):
        self.nominal, self.reliable, self.t_s = nominal, reliable, t_s

    def sample(self, t, y, z_ref, U):
        return (self.reliable if t >= self.t_s else self.nominal).sample(t, y, z_ref, U)


@pytest.mark.slow
def test_accommodated_run_equals_reliable_gain_run_bit_for_bit(mission):
    sc, K_rel = mission
    act = Actuator(fault=Fault(kind="loe", time=201.0, value=0.3))
    realism = Realism(control_rate=10.0, actuator=act, sensors=Sensors(seed=7))
    out = simulate_ftc(sc, realism, EAGER, K_rel, backend="c")
    if out.t_switch is None:
        pytest.fail(f"the eager detector did not switch (detection {out.detection})")
    h = 0.1
    nom = python_sampler(build_closed_loop(sc, HinfController(resolve_gain(sc)), act), h)
    rel = python_sampler(build_closed_loop(sc, HinfController(K_rel), act), h)
    ref = simulate_realistic(
        sc, None, realism, backend="c", sampler=_Switch(nom, rel, out.t_switch)
    )
    np.testing.assert_array_equal(out.result.x, ref.x)
    np.testing.assert_array_equal(out.result.u_sample, ref.u_sample)
    # The plain reliable-gain controller on the measurements after the switch: same commands.
    rel2 = python_sampler(build_closed_loop(sc, HinfController(K_rel), act), h)
    k = np.round(out.result.t_sample / out.result.dt).astype(int)
    after = out.result.t_sample >= out.t_switch
    u = [
        rel2.sample(t, y, out.result.z_ref[j], out.result.U[j])[0]
        for t, y, j in zip(out.result.t_sample[after], out.result.y_sample[after], k[after],
                           strict=True)
    ]  # fmt: skip
    np.testing.assert_array_equal(np.array(u), out.result.u_sample[after])


@pytest.mark.slow
@pytest.mark.parametrize(("kind", "value"), [("stuck", None), ("hardover", -1.0)])
def test_stuck_and_hardover_abort_with_ascent(mission, kind, value):
    # Detected and isolated within 5 s of the fault (measured 1-4 s), then aborted.
    sc, K_rel = mission
    realism = Realism(
        control_rate=10.0,
        actuator=Actuator(fault=Fault(kind=kind, time=201.0, value=value)),
        sensors=Sensors(seed=3),
    )
    out = simulate_ftc(sc, realism, EAGER, K_rel, backend="c")
    # EAGER may first switch on a false alarm (isolated as loe, lambda ~ 1); it re-arms.
    assert out.detection is not None and out.detection.kind == kind
    assert 201.0 <= out.t_abort <= 206.0
    assert out.outcome.startswith(f"aborted (ascent) at {out.t_abort:g} s")
    assert out.ascent is not None
    # The ascent segment starts from the state at the abort (same depth, to 1e-12 m).
    k = int(round(out.t_abort / out.result.dt))
    assert out.ascent.x[0, 3] == pytest.approx(out.result.x[k, 3], abs=1e-12)


@pytest.fixture(scope="module")
def calibrated():
    base = scenario("nominal", duration=300.0)
    return base, calibrate(base, runs=6, seed=0, false_alarm_rate=2.0)


@pytest.mark.slow
def test_fault_free_noisy_run_gives_no_alarm_at_calibrated_threshold(calibrated):
    base, settings = calibrated
    # Threshold: the (1 - p) quantile of the calibration maxima, p = 2/h * 300 s = 1/6.
    maxima = settings.provenance["maxima"]
    assert settings.threshold == np.quantile(maxima, 1 - 1 / 6, method="higher")
    res = simulate_realistic(
        base, None, Realism(control_rate=10.0, actuator=Actuator(), sensors=Sensors(seed=99)),
        backend="c",
    )  # fmt: skip
    det = FaultDetector(settings, base.vehicle.stern_limit)
    for s in residual_series(res, ParityResidual(base.vehicle, 10.0, Sensors().sigma)):
        det.feed(s)
    assert det.detection is None


@pytest.mark.slow
def test_loss_of_effectiveness_detected_within_stated_delay(calibrated):
    # A loss of effectiveness at the start of a depth step (fin busy) is detected within
    # 10 s (the stated delay; the seeded evaluation measures p95 of all kinds, docs).
    base, settings = calibrated
    fault = Fault(kind="loe", time=200.5, value=0.3)
    res = simulate_realistic(
        base, None,
        Realism(control_rate=10.0, actuator=Actuator(fault=fault), sensors=Sensors(seed=11)),
        backend="c",
    )  # fmt: skip
    det = FaultDetector(settings, base.vehicle.stern_limit)
    for s in residual_series(res, ParityResidual(base.vehicle, 10.0, Sensors().sigma)):
        det.feed(s)
    assert det.detection is not None
    assert fault.time <= det.detection.t_alarm <= fault.time + 10.0
