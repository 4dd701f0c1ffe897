"""``hinf-ftc``: the H-infinity depth controller with fault detection and accommodation.

A sampled-data controller (the ``sampler`` of :func:`auvcas.sim.sampled.simulate_realistic`)
that runs the nominal H-infinity gain, feeds each sample to the parity residual
(:mod:`auvcas.faults.residual`) and the detector (:mod:`auvcas.faults.detector`), and acts
once the detector has isolated a fault:

- **loss of effectiveness: switch** (once) to the reliable gain (:mod:`auvcas.design.reliable`,
  certified for every effectiveness in ``[lambda_min, 1]``) from that sample on.  The
  H-infinity law is static (no controller state), so nothing has to be handed over: from
  the switch on the controller *is* the reliable-gain controller, bit for bit.  The estimate
  of lambda is reported, not used (no rescaling).  The detector is then re-armed, so that a
  stuck fin or hard-over that follows is still caught.
- **stuck fin or hard-over: abort.**  The stern plane is the only actuator of the diving
  plane, so depth control is lost.  The supervisor commands the emergency ascent: it drops
  a weight (a buoyancy step of ``drop_weight`` N, default :data:`DEFAULT_DROP_FRACTION` of
  the vehicle's weight) and the run is reported as ``aborted (ascent)`` with the time.

The ascent is simulated as a second segment (:func:`simulate_ftc`): from the state at the
abort, on the vehicle with ``buoyancy + drop_weight``, with the fin commanded open loop to
the angle the fault left it at (stuck: the isolated angle; hard-over: the limit) -- the
servo restarts at 0 rad and reaches that angle within a few time constants, an
approximation of the first ~0.3 s of the segment.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvcas.control.hinf import HinfController
from auvcas.control.open_loop import OpenLoop
from auvcas.faults.detector import Detection, DetectorSettings, FaultDetector
from auvcas.faults.residual import ParityResidual
from auvcas.model.actuator import Actuator
from auvcas.sim.closed_loop import build_closed_loop
from auvcas.sim.sampled import DEFAULT_SIGMA, Realism, python_sampler, simulate_realistic
from auvcas.sim.scenarios import Scenario, resolve_gain

__all__ = [
    "DEFAULT_DROP_FRACTION",
    "SURFACE_DEPTH",
    "FTCDesign",
    "FTCResult",
    "FTCSampler",
    "simulate_ftc",
]

#: Default drop weight as a fraction of the vehicle's weight (2 %).
DEFAULT_DROP_FRACTION = 0.02
#: Depth [m] at which an ascending vehicle counts as surfaced.
SURFACE_DEPTH = 0.5


class FTCSampler:
    """Nominal gain, detector, switch to the reliable gain, abort flag (module docstring).

    Parameters
    ----------
    nominal, reliable : objects with ``sample(t, y, z_ref, U) -> (u, theta_d)``
        The two H-infinity samplers (:func:`auvcas.sim.sampled.python_sampler`).
    residual : ResidualGenerator
    detector : FaultDetector
    """

    def __init__(self, nominal: Any, reliable: Any, residual: Any, detector: FaultDetector):
        self._nominal, self._reliable = nominal, reliable
        self.residual, self.detector = residual, detector
        self.mode = "nominal"
        self.t_switch: float | None = None
        self.t_abort: float | None = None
        self.residuals: list[Any] = []
        self.detections: list[Detection] = []

    def sample(self, t: float, y: np.ndarray, z_ref: float, U: float) -> tuple[float, float]:
        """Command [rad] and theta_D [rad] at sample ``t`` [s]."""
        s = self.residual.update(t, y, U)
        if s is not None:
            self.residuals.append(s)
        det = self.detector.feed(s)
        if det is not None and det.kind is not None and self.mode != "abort":
            self.detections.append(det)
            if det.kind != "loe":
                self.mode, self.t_abort = "abort", float(t)
            else:
                if self.mode == "nominal":
                    self.mode, self.t_switch = "reliable", float(t)
                # Re-armed: a stuck fin or hard-over may still follow.
                self.detector = FaultDetector(self.detector.settings, self.detector.limit)
        active = self._reliable if self.mode == "reliable" else self._nominal
        u, th = active.sample(t, y, z_ref, U)
        self.residual.command(u)
        return u, th

    @property
    def detection(self) -> Detection | None:
        """The isolation that decided the mode (the last one), else a pending alarm."""
        return self.detections[-1] if self.detections else self.detector.detection


@dataclass(frozen=True)
class FTCResult:
    """A ``hinf-ftc`` run.

    Attributes
    ----------
    result : SampledResult
        The run with the depth controller (after an abort it shows what the vehicle would
        have done without the ascent: the fin is dead, the gain irrelevant).
    ascent : SampledResult or None
        The ascent segment after an abort (time from the abort).
    detection : Detection or None
    t_switch, t_abort : float or None
        Time of the switch to the reliable gain / of the abort [s].
    t_surfaced : float or None
        Time the ascent reached :data:`SURFACE_DEPTH` [s] (None: not within the mission).
    outcome : str
        ``"completed"``, ``"completed (reliable gain from T s)"``, ``"aborted (ascent) at
        T s, surfaced at S s"`` or ``"aborted (ascent) at T s, not surfaced"``.
    residuals : list of ResidualSample
    """

    result: Any
    ascent: Any
    detection: Detection | None
    t_switch: float | None
    t_abort: float | None
    t_surfaced: float | None
    outcome: str
    residuals: list[Any]


def simulate_ftc(
    sc: Scenario,
    realism: Realism,
    settings: DetectorSettings,
    reliable_gain: Any,
    *,
    backend: str = "rk4",
    drop_weight: float | None = None,
) -> FTCResult:
    """Run ``hinf-ftc`` on a scenario (the supervisor's ascent after an abort included).

    Parameters
    ----------
    sc : Scenario
        Mission (its H-infinity gain is the nominal gain).
    realism : Realism
        Control rate, servo (with the fault to inject) and sensors; a control rate is needed.
    settings : DetectorSettings
        Calibrated detector.
    reliable_gain : sequence of 3 floats
        The reliable gain (:func:`auvcas.design.reliable.design_reliable`).
    backend : {"rk4", "c", "cvodes"}
        Plant integrator.
    drop_weight : float, optional
        Buoyancy step of the emergency ascent [N] (default :data:`DEFAULT_DROP_FRACTION`
        of the weight).
    """
    if realism.control_rate is None:
        raise ValueError("hinf-ftc is a sampled-data controller: give a control rate")
    act = realism.actuator if realism.actuator is not None else Actuator()
    realism = dataclasses.replace(realism, actuator=act)
    h = 1.0 / realism.control_rate
    K_nom = resolve_gain(sc)
    nominal = python_sampler(build_closed_loop(sc, HinfController(K_nom), act), h)
    reliable = python_sampler(build_closed_loop(sc, HinfController(reliable_gain), act), h)
    sigma = DEFAULT_SIGMA if realism.sensors is None else realism.sensors.sigma
    limit = act.limit or sc.controller_vehicle.stern_limit
    residual = ParityResidual(
        sc.controller_vehicle, realism.control_rate, sigma, tau=act.tau,
        rate_limit=act.rate_limit, limit=limit,
    )  # fmt: skip
    ftc = FTCSampler(nominal, reliable, residual, FaultDetector(settings, limit))
    res = simulate_realistic(sc, None, realism, backend=backend, sampler=ftc)
    if ftc.t_abort is not None:
        return _ascent(sc, realism, ftc, res, ftc.t_abort, limit, backend, drop_weight)
    outcome = (
        "completed"
        if ftc.t_switch is None
        else f"completed (reliable gain from {ftc.t_switch:g} s)"
    )
    return FTCResult(res, None, ftc.detection, ftc.t_switch, None, None, outcome, ftc.residuals)


def _ascent(sc, realism, ftc, res, t_abort, limit, backend, drop_weight) -> FTCResult:
    det = ftc.detection
    angle = limit * det.value if det.kind == "hardover" else det.value
    v = sc.vehicle
    drop = DEFAULT_DROP_FRACTION * v.weight if drop_weight is None else float(drop_weight)
    k = int(round(t_abort / res.dt))
    k = min(k, res.x.shape[0] - 1)
    x0 = tuple(float(a) for a in res.x[k])
    remaining = max(sc.duration - t_abort, 1.0)
    asc = dataclasses.replace(
        sc, vehicle=dataclasses.replace(v, buoyancy=v.buoyancy + drop),
        design_vehicle=sc.controller_vehicle, x0=x0, duration=remaining,
    )  # fmt: skip
    seg_realism = Realism(control_rate=realism.control_rate, actuator=Actuator(limit=limit))
    seg = simulate_realistic(
        asc, OpenLoop(knots=((0.0, float(angle)),)), seg_realism, backend=backend
    )
    up = np.nonzero(seg.x[:, 3] <= SURFACE_DEPTH)[0]
    t_surf = None if up.size == 0 else t_abort + float(seg.t[up[0]])
    outcome = f"aborted (ascent) at {t_abort:g} s, " + (
        f"surfaced at {t_surf:.1f} s" if t_surf is not None else "not surfaced"
    )
    return FTCResult(res, seg, det, ftc.t_switch, t_abort, t_surf, outcome, ftc.residuals)


@dataclass(frozen=True)
class FTCDesign:
    """What ``hinf-ftc`` needs, stored together: both gains and the calibrated detector.

    Attributes
    ----------
    vehicle : str
        Vehicle name.
    surge : float
        Design speed U [m/s].
    case : str
        Scenario.
    nominal_gain, reliable_gain : numpy.ndarray, shape (3,)
        H-infinity gains (the reliable one certified on ``[lambda_min, 1]``).
    lambda_min : float
        Smallest effectiveness of the reliable design.
    reliable_alpha : float
        Its certified bound.
    detector : DetectorSettings
    """

    vehicle: str
    surge: float
    case: str
    nominal_gain: np.ndarray
    reliable_gain: np.ndarray
    lambda_min: float
    reliable_alpha: float
    detector: DetectorSettings

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (the file ``auvcas ftc --out`` writes)."""
        return {
            "format": "auvcas-ftc-design",
            "vehicle": self.vehicle,
            "surge": self.surge,
            "scenario": self.case,
            "nominal_gain": np.asarray(self.nominal_gain).tolist(),
            "reliable_gain": np.asarray(self.reliable_gain).tolist(),
            "lambda_min": self.lambda_min,
            "reliable_alpha": self.reliable_alpha,
            "detector": self.detector.to_dict(),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> FTCDesign:
        """Inverse of :meth:`to_dict`; ValueError naming a missing or bad field."""
        if d.get("format") != "auvcas-ftc-design":
            raise ValueError("not an auvcas FTC design file (format != 'auvcas-ftc-design')")
        try:
            return cls(
                vehicle=str(d["vehicle"]),
                surge=float(d["surge"]),
                case=str(d["scenario"]),
                nominal_gain=np.asarray(d["nominal_gain"], dtype=float).reshape(3),
                reliable_gain=np.asarray(d["reliable_gain"], dtype=float).reshape(3),
                lambda_min=float(d["lambda_min"]),
                reliable_alpha=float(d["reliable_alpha"]),
                detector=DetectorSettings.from_dict(d["detector"]),
            )
        except KeyError as exc:
            raise ValueError(f"FTC design file lacks field {exc.args[0]!r}") from None
