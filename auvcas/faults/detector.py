"""Stern-plane fault detection and isolation on a residual (:mod:`auvcas.faults.residual`).

Detection.  The statistic is the mean square of the last ``window`` residuals in units of
the healthy residual's standard deviation ``sigma0``,

``J_k = (1 / N) sum_(j = k - N + 1..k) (r_j / sigma0)^2``,

and an alarm is raised the first time ``J_k > threshold``; residuals before ``arm_time``
(the start-up transient) are ignored.  ``sigma0`` and the threshold
come from a calibration (:func:`auvcas.campaign.fault_calibration.calibrate`): fault-free
noisy missions with the coefficient spread of a campaign, the threshold set from a stated
false-alarm rate per hour.

Isolation.  After an alarm the detector collects ``isolation`` more samples and fits
``delta_obs = a + lambda delta_model`` by least squares on them (the fin the motion shows
against the fin the model expects):

- ``|median(delta_obs)|`` over the second half of those samples ``>= HARDOVER_FRACTION``
  times the stern limit: **hard-over** (to the side of its sign);
- otherwise ``lambda < STUCK_LAMBDA`` (the fin does not follow the command): **stuck**, at
  the angle ``mean(delta_obs)``;
- otherwise **loss of effectiveness** with the estimate ``lambda`` (clipped to [0, 1]).

When the model's fin hardly moves over those samples (standard deviation below
``EXCITATION`` rad) the slope is not identifiable and ``lambda = mean(delta_obs) /
mean(delta_model)`` is used (or, with ``|mean(delta_model)| < EXCITATION``, the fault is
called stuck at ``mean(delta_obs)``).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvcas.faults.residual import ResidualSample

__all__ = [
    "DEFAULT_ARM_TIME",
    "DEFAULT_ISOLATION",
    "DEFAULT_WINDOW",
    "EXCITATION",
    "HARDOVER_FRACTION",
    "STUCK_LAMBDA",
    "Detection",
    "DetectorSettings",
    "FaultDetector",
    "isolate",
]

#: Samples in the detection window (1 s at 10 Hz).
DEFAULT_WINDOW = 10
#: Time [s] after the start of a mission before the detector is armed: the start-up
#: transient from the initial state drives the fin hard, where the coefficient spread shows
#: up in the residual as strongly as a fault.
DEFAULT_ARM_TIME = 30.0
#: Samples collected after an alarm before the fault is isolated (2 s at 10 Hz).
DEFAULT_ISOLATION = 20
#: Fraction of the stern limit above which a fin seen at rest after an alarm is a hard-over.
HARDOVER_FRACTION = 0.8
#: Effectiveness below which the fin is taken not to follow the command (stuck).
STUCK_LAMBDA = 0.15
#: Spread [rad] of the model's fin angle needed to fit the slope lambda.
EXCITATION = 0.01


@dataclass(frozen=True)
class DetectorSettings:
    """Calibrated detector settings (stored with the design).

    Attributes
    ----------
    sigma0 : float
        Standard deviation of the healthy residual [rad].
    threshold : float
        Alarm level of ``J`` (dimensionless).
    window : int
        Samples in the detection window.
    isolation : int
        Samples after an alarm used to isolate the fault.
    false_alarm_rate : float
        The false-alarm rate per hour the threshold was set for.
    arm_time : float
        Residuals before this time [s] are ignored (:data:`DEFAULT_ARM_TIME`).
    provenance : dict
        How it was calibrated (vehicle, speed, scenario, rate, runs, spread, seed, ...).
    """

    sigma0: float
    threshold: float
    window: int = DEFAULT_WINDOW
    isolation: int = DEFAULT_ISOLATION
    false_alarm_rate: float = float("nan")
    arm_time: float = DEFAULT_ARM_TIME
    provenance: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not (self.sigma0 > 0 and np.isfinite(self.sigma0)):
            raise ValueError(f"sigma0 must be > 0, got {self.sigma0!r}")
        if not (self.threshold > 0 and np.isfinite(self.threshold)):
            raise ValueError(f"threshold must be > 0, got {self.threshold!r}")
        for name in ("window", "isolation"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 2:
                raise ValueError(f"{name} must be an integer >= 2, got {v!r}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {
            "sigma0": self.sigma0,
            "threshold": self.threshold,
            "window": self.window,
            "isolation": self.isolation,
            "false_alarm_rate_per_hour": self.false_alarm_rate,
            "arm_time": self.arm_time,
            "provenance": dict(self.provenance),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> DetectorSettings:
        """Inverse of :meth:`to_dict`."""
        return cls(
            sigma0=float(d["sigma0"]),
            threshold=float(d["threshold"]),
            window=int(d["window"]),
            isolation=int(d["isolation"]),
            false_alarm_rate=float(d.get("false_alarm_rate_per_hour", float("nan"))),
            arm_time=float(d.get("arm_time", DEFAULT_ARM_TIME)),
            provenance=dict(d.get("provenance", {})),
        )


@dataclass(frozen=True)
class Detection:
    """An alarm and, once isolated, the fault it names.

    Attributes
    ----------
    t_alarm : float
        Time of the alarm [s].
    t_isolated : float or None
        Time the fault kind was decided [s] (None until then).
    kind : str or None
        ``"loe"``, ``"stuck"`` or ``"hardover"`` (None until isolated).
    value : float or None
        ``loe``: estimated lambda; ``stuck``: estimated angle [rad]; ``hardover``: sign.
    """

    t_alarm: float
    t_isolated: float | None = None
    kind: str | None = None
    value: float | None = None


def isolate(delta_obs: np.ndarray, delta_model: np.ndarray, limit: float) -> tuple[str, float]:
    """Fault kind and value from post-alarm fin angles (module docstring rules).

    Parameters
    ----------
    delta_obs, delta_model : numpy.ndarray
        Fin angles the motion shows and the model expects [rad].
    limit : float
        Stern limit [rad].
    """
    do = np.asarray(delta_obs, dtype=float)
    dm = np.asarray(delta_model, dtype=float)
    tail = float(np.median(do[do.size // 2 :]))
    if abs(tail) >= HARDOVER_FRACTION * limit:
        return "hardover", float(np.sign(tail))
    if float(np.std(dm)) >= EXCITATION:
        lam = float(np.polyfit(dm, do, 1)[0])
    elif abs(float(np.mean(dm))) >= EXCITATION:
        lam = float(np.mean(do) / np.mean(dm))
    else:
        return "stuck", float(np.mean(do))
    if lam < STUCK_LAMBDA:
        return "stuck", float(np.mean(do))
    return "loe", float(min(max(lam, 0.0), 1.0))


class FaultDetector:
    """Alarm and isolation over a stream of :class:`ResidualSample`.

    Parameters
    ----------
    settings : DetectorSettings
    limit : float
        Stern limit [rad] (for the hard-over rule).
    """

    def __init__(self, settings: DetectorSettings, limit: float) -> None:
        self.settings = settings
        self.limit = float(limit)
        self._win: deque[float] = deque(maxlen=settings.window)
        self._post: list[ResidualSample] = []
        self.detection: Detection | None = None
        self.J: list[float] = []

    def statistic(self) -> float:
        """Current ``J`` (0 until the window is full)."""
        if len(self._win) < self.settings.window:
            return 0.0
        return float(np.mean(np.square(self._win))) / self.settings.sigma0**2

    def feed(self, s: ResidualSample | None) -> Detection | None:
        """Take one residual; return the detection (alarm, then isolated) or None."""
        if s is None or s.t < self.settings.arm_time:
            return self.detection
        det = self.detection
        if det is None:
            self._win.append(s.r)
            J = self.statistic()
            self.J.append(J)
            if J > self.settings.threshold:
                self.detection = Detection(t_alarm=s.t)
            return self.detection
        self.J.append(float("nan"))
        if det.kind is None:
            self._post.append(s)
            if len(self._post) >= self.settings.isolation:
                kind, value = isolate(
                    np.array([p.delta_obs for p in self._post]),
                    np.array([p.delta_model for p in self._post]),
                    self.limit,
                )
                self.detection = Detection(
                    t_alarm=det.t_alarm, t_isolated=s.t, kind=kind, value=value
                )
        return self.detection


def statistic_series(r: np.ndarray, sigma0: float, window: int) -> np.ndarray:
    """``J`` of every sample of a residual series (0 until the window is full)."""
    r2 = np.square(np.asarray(r, dtype=float)) / sigma0**2
    c = np.concatenate([[0.0], np.cumsum(r2)])
    J = np.zeros(r2.size)
    if r2.size >= window:
        J[window - 1 :] = (c[window:] - c[:-window]) / window
    return J
