"""Output feedback in the sampled loop (``simulate --estimator``).

Truth sources: the depth command (offset-free: the final depth equals it), the same run
without an estimator (the offset the disturbance states remove), and the CSV written
(the estimation RMS recomputed from it by hand).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from auvcas.model.presets import remus100
from auvcas.sim.estimated import Estimation, simulate_estimated
from auvcas.sim.sampled import Realism, Sensors, simulate_realistic
from auvcas.sim.scenarios import scenario
from tests._cli import run_cli


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["kf", "ekf"])
def test_disturbance_estimate_gives_offset_free_depth(kind) -> None:
    # REMUS 100, perturbed case: the vehicle is not neutrally buoyant at the origin, so the
    # H-inf law alone settles off the 2-m command (the Monte Carlo note's 8-45 % SSE)
    sc = scenario("perturbed", vehicle=remus100(), surge=1.5, design_point="origin")
    real = Realism(control_rate=10.0)
    base = simulate_realistic(sc, None, Realism(control_rate=10.0, sensors=Sensors()),
                              duration=200.0)  # fmt: skip
    res = simulate_estimated(sc, None, real, Estimation(kind=kind), duration=200.0)
    tail = res.t >= 180.0
    err_base = abs(np.mean(base.x[tail, 3]) - 2.0)
    err = abs(np.mean(res.x[tail, 3]) - 2.0)
    assert err_base > 0.05  # 2.5 % of the step at least: the offset exists
    # offset-free up to the noise and the slow tail of the guidance: < 1 % of the 2-m step
    assert err < 0.02


@pytest.mark.slow
def test_simulate_estimator_csv_and_rms(tmp_path, capsys) -> None:
    rc, out, _ = run_cli(
        ["simulate", "--vehicle", "remus100", "--control-rate", "10", "--estimator", "kf",
         "--duration", "20", "--backend", "rk4", "--json", "--out", str(tmp_path)], capsys,
    )  # fmt: skip
    assert rc == 0
    doc = json.loads(out)
    assert doc["estimation"].startswith("estimator kf from depth")
    data = np.genfromtxt(tmp_path / "trajectory.csv", delimiter=",", names=True)
    cols = data.dtype.names
    assert cols[-6:] == ("w_hat", "q_hat", "theta_hat", "z_hat", "d_w_hat", "d_q_hat")
    rows = data[::10]  # the 10-Hz samples on the 0.01-s grid (the estimate is held between)
    for name in ("w", "q", "theta", "z"):
        rms = np.sqrt(np.mean((rows[name + "_hat"] - rows[name]) ** 2))
        assert doc["estimation_rms"][name] == pytest.approx(rms, rel=1e-9)  # %.17g in CSV


@pytest.mark.parametrize(
    ("argv", "msg"),
    [
        (["--estimator", "ekf"], "--estimator ekf needs --control-rate"),
        (["--estimator", "kf", "--control-rate", "10", "--sensors", "pitch"], "unobservable"),
        (["--estimator", "kf", "--control-rate", "10", "--sensors", "depth@3,pitch"],
         "cannot run at the control rate 10 Hz"),
        (["--sensors", "depth"], "--sensors needs --estimator"),
        (["--estimator", "kf", "--control-rate", "10", "--sensors", "sonar"], "unknown sensor"),
        (["--estimator", "kf", "--control-rate", "10", "--sensors", "depth=0"], "sigma must be"),
    ],
)  # fmt: skip
def test_estimator_flag_errors(argv, msg, capsys) -> None:
    rc, _, err = run_cli(["simulate", *argv], capsys)
    assert rc == 2
    lines = [ln for ln in err.strip().splitlines() if "error:" in ln]
    assert len(lines) == 1 and msg in lines[0] and "Traceback" not in err


def test_diverging_estimator_is_its_own_status(monkeypatch, capsys) -> None:
    from auvcas.estimation.kalman import KalmanFilter

    real_predict = KalmanFilter.predict

    def broken(self, t, delta, U):  # a covariance that stops being positive definite at 1 s
        real_predict(self, t, delta, U)
        if t >= 1.0 - 1e-9:
            self.P = -self.P
            self._check(t + self.design.model.h)

    monkeypatch.setattr(KalmanFilter, "predict", broken)
    rc, out, err = run_cli(
        ["simulate", "--control-rate", "10", "--estimator", "kf", "--duration", "5",
         "--backend", "rk4", "--json"], capsys,
    )  # fmt: skip
    doc = json.loads(out)
    assert rc == 3 and doc["status"] == "diverged (estimator)"
    assert doc["diverged_at_s"] == pytest.approx(1.1, abs=1e-9)  # the prior of the next sample
    assert "not positive definite" in doc["status_reason"] and "diverged (estimator)" in err


@pytest.mark.parametrize(
    ("argv", "msg"),
    [
        (["--control-rate", "10"], "--control-rate goes with --estimator"),
        (["--sensors", "depth"], "--sensors needs --estimator"),
        (["--estimator", "kf", "--sensors", "pitch"], "unobservable"),
    ],
)
def test_montecarlo_estimator_flag_errors(argv, msg, capsys) -> None:
    rc, _, err = run_cli(["montecarlo", "--scenario", "perturbed", "--runs", "2", *argv], capsys)
    assert rc == 2 and msg in err and "Traceback" not in err
