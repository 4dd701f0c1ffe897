"""Calibration and evaluation of the stern-plane fault detector by Monte Carlo.

:func:`calibrate` runs fault-free sampled-data missions with sensor noise
(:class:`~auvcas.sim.sampled.Sensors`, a seed per run) on vehicles drawn with the
campaign's coefficient spread (:class:`~auvcas.campaign.draws.DrawLaw`,
:func:`~auvcas.campaign.draws.drawn_scenario`; the detector keeps the preset model), computes
the parity residual of each (:mod:`auvcas.faults.residual`) and sets

- ``sigma0``: the standard deviation of all residuals after ``arm_time``, pooled;
- ``threshold``: the ``1 - p`` quantile of the per-mission maxima of the statistic ``J``
  (:mod:`auvcas.faults.detector`), ``p = rate * T / 3600`` the probability of one false
  alarm in a mission of ``T`` seconds at the stated rate per hour (with fewer than ``1 /
  p`` missions the quantile is the largest maximum, and the rate is then not resolved).

:func:`evaluate` runs another seeded set, half fault-free (false alarms per hour of
mission) and half with one fault each (kind uniform over loss of effectiveness, stuck and
hard-over, time ``U[FAULT_WINDOW]``, lambda ``U[LAMBDA_RANGE]``, hard-over side +-1 with
equal odds), and reports the detection delay (p50, p95), the missed detections and the
isolation accuracy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from auvcas.campaign.draws import DrawLaw, draw_campaign, drawn_scenario
from auvcas.faults.detector import (
    DEFAULT_ARM_TIME,
    DetectorSettings,
    FaultDetector,
    statistic_series,
)
from auvcas.faults.residual import ParityResidual, residual_series
from auvcas.model.actuator import Actuator, Fault
from auvcas.sim.sampled import DEFAULT_SIGMA, Realism, Sensors, simulate_realistic
from auvcas.sim.scenarios import Scenario

__all__ = [
    "DEFAULT_FALSE_ALARM_RATE",
    "FAULT_WINDOW",
    "LAMBDA_RANGE",
    "DetectionFigures",
    "calibrate",
    "evaluate",
]

#: Default false-alarm rate the threshold is set for [alarms per hour of mission].
DEFAULT_FALSE_ALARM_RATE = 0.5
#: Fault start times of the evaluation set [s].
FAULT_WINDOW = (50.0, 550.0)
#: Remaining lift fraction of the loss-of-effectiveness faults of the evaluation set.
LAMBDA_RANGE = (0.3, 1.0)
#: Fault kinds the detector isolates.
KINDS = ("loe", "stuck", "hardover")


def _run(base: Scenario, values: dict[str, float], seed: int, rate: float, fault, sigma):
    sc = drawn_scenario(base, values)
    realism = Realism(
        control_rate=rate, actuator=Actuator(fault=fault), sensors=Sensors(sigma=sigma, seed=seed)
    )
    res = simulate_realistic(sc, None, realism, backend="c")
    gen = ParityResidual(base.controller_vehicle, rate, sigma)
    return res, residual_series(res, gen)


def calibrate(
    base: Scenario,
    *,
    runs: int = 24,
    seed: int = 0,
    false_alarm_rate: float = DEFAULT_FALSE_ALARM_RATE,
    control_rate: float = 10.0,
    spread: float = 0.2,
    window: int = 50,
    isolation: int = 20,
    arm_time: float = DEFAULT_ARM_TIME,
    sigma: tuple[float, float, float, float] = DEFAULT_SIGMA,
) -> DetectorSettings:
    """Detector settings from ``runs`` fault-free noisy missions (module docstring).

    Parameters
    ----------
    base : Scenario
        Mission, vehicle and design speed (the H-infinity gain of the scenario flies it).
    runs, seed : int
        Number of missions and the campaign seed.
    false_alarm_rate : float
        Stated false alarms per hour of mission, > 0.
    control_rate : float
        f_s [Hz].
    spread : float
        Coefficient spread of the drawn vehicles (:class:`DrawLaw`).
    window, isolation : int
        Detector windows [samples].
    arm_time : float
        The detector ignores residuals before this time [s] (start-up transient).
    sigma : 4 floats
        Sensor noise of ``(w, q, theta, z)``.
    """
    if not false_alarm_rate > 0:
        raise ValueError(f"false_alarm_rate must be > 0 per hour, got {false_alarm_rate!r}")
    draws = draw_campaign(runs, seed, DrawLaw(spread=spread))
    res_all, maxima = [], []
    for i in range(runs):
        _, rs = _run(base, draws.row(i), i, control_rate, None, sigma)
        res_all.append(np.array([s.r for s in rs if s.t >= arm_time]))
    sigma0 = float(np.std(np.concatenate(res_all)))
    for r in res_all:
        maxima.append(float(np.max(statistic_series(r, sigma0, window))))
    p = false_alarm_rate * base.duration / 3600.0
    q = min(1.0, max(0.0, 1.0 - p))
    threshold = float(np.quantile(maxima, q, method="higher"))
    return DetectorSettings(
        sigma0=sigma0,
        threshold=threshold,
        window=window,
        isolation=isolation,
        false_alarm_rate=float(false_alarm_rate),
        arm_time=float(arm_time),
        provenance={
            "vehicle": base.vehicle.name,
            "surge": base.surge,
            "scenario": base.name,
            "control_rate": control_rate,
            "runs": runs,
            "seed": seed,
            "spread": spread,
            "mission_duration": base.duration,
            "per_mission_false_alarm_probability": p,
            "quantile": q,
            "resolved": runs >= 1.0 / p if p > 0 else False,
            "sigma": list(sigma),
            "maxima": maxima,
        },
    )


@dataclass(frozen=True)
class DetectionFigures:
    """Detector figures of a seeded evaluation campaign.

    Attributes
    ----------
    delays : numpy.ndarray
        Detection delays (alarm time - fault time) of the detected faults [s].
    false_alarms : int
        Fault-free missions with an alarm (at most one counted per mission: the detector
        latches).
    fault_free_hours : float
        Hours of fault-free mission flown.
    missed : int
        Faulty missions with no alarm after the fault.
    faulty : int
        Faulty missions.
    isolated_right : int
        Detected faults whose kind was isolated correctly.
    lambda_errors : numpy.ndarray
        ``lambda_hat - lambda`` of the correctly isolated losses of effectiveness.
    records : list of dict
        One per faulty mission: kind, time, value, alarm, isolated kind and value.
    """

    delays: np.ndarray
    false_alarms: int
    fault_free_hours: float
    missed: int
    faulty: int
    isolated_right: int
    lambda_errors: np.ndarray
    records: list[dict[str, Any]]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""
        det = self.delays
        return {
            "delay_p50": float(np.percentile(det, 50)) if det.size else None,
            "delay_p95": float(np.percentile(det, 95)) if det.size else None,
            "false_alarms_per_hour": self.false_alarms / self.fault_free_hours
            if self.fault_free_hours
            else None,
            "false_alarms": self.false_alarms,
            "fault_free_hours": self.fault_free_hours,
            "missed": self.missed,
            "faulty": self.faulty,
            "isolation_accuracy": self.isolated_right / det.size if det.size else None,
            "lambda_error_max": float(np.max(np.abs(self.lambda_errors)))
            if self.lambda_errors.size
            else None,
            "records": self.records,
        }


def _detect(settings: DetectorSettings, rs, limit: float):
    det = FaultDetector(settings, limit)
    for s in rs:
        det.feed(s)
    return det.detection


def evaluate(
    base: Scenario,
    settings: DetectorSettings,
    *,
    runs: int = 24,
    seed: int = 1,
    control_rate: float = 10.0,
    spread: float = 0.2,
    sigma: tuple[float, float, float, float] = DEFAULT_SIGMA,
) -> DetectionFigures:
    """Detector figures on ``runs`` new missions, half fault-free, half faulty (module doc)."""
    draws = draw_campaign(runs, seed, DrawLaw(spread=spread))
    rng = np.random.default_rng(np.random.SeedSequence([seed, 24]))
    limit = base.controller_vehicle.stern_limit
    delays, lam_err, records = [], [], []
    false_alarms, missed, right, faulty, free_s = 0, 0, 0, 0, 0.0
    for i in range(runs):
        fault = None
        if i % 2 == 1:
            kind = KINDS[int(rng.integers(3))]
            t_f = float(rng.uniform(*FAULT_WINDOW))
            value = {
                "loe": float(rng.uniform(*LAMBDA_RANGE)),
                "stuck": None,
                "hardover": float(rng.choice([-1.0, 1.0])),
            }[kind]
            fault = Fault(kind=kind, time=t_f, value=value)
        _, rs = _run(base, draws.row(i), 1000 + i, control_rate, fault, sigma)
        d = _detect(settings, rs, limit)
        if fault is None:
            free_s += base.duration
            false_alarms += d is not None
            continue
        faulty += 1
        rec = {"kind": fault.kind, "time": fault.time, "value": fault.value, "alarm": None,
               "isolated": None, "estimate": None}  # fmt: skip
        if d is None or d.t_alarm < fault.time:
            missed += d is None
            if d is not None:
                rec["alarm"] = d.t_alarm  # a false alarm before the fault
        else:
            delays.append(d.t_alarm - fault.time)
            rec.update(alarm=d.t_alarm, isolated=d.kind, estimate=d.value)
            if d.kind == fault.kind:
                right += 1
                if fault.kind == "loe":
                    lam_err.append(d.value - fault.value)
        records.append(rec)
    return DetectionFigures(
        delays=np.array(delays),
        false_alarms=false_alarms,
        fault_free_hours=free_s / 3600.0,
        missed=missed,
        faulty=faulty,
        isolated_right=right,
        lambda_errors=np.array(lam_err),
        records=records,
    )


def with_duration(base: Scenario, duration: float) -> Scenario:
    """``base`` with another mission length [s] (a shorter calibration for tests)."""
    return (
        replace(base, duration=float(duration))
        if not math.isclose(duration, base.duration)
        else base
    )
