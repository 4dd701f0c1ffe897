"""Output feedback in the sampled-data loop: an estimator between the sensors and the law.

At each control sample the estimator (:mod:`auvcas.estimation`) corrects its prior with
the channels of the sensor set (the measurement of the loop: true state plus seeded
noise, :class:`~auvcas.sim.sampled.Sensors`, at the sensor set's sigmas), the law reads
the estimate ``(w, q, theta, z)`` instead of the measurement, and the estimator predicts
to the next sample with the command the law returned.  For the H-inf laws (fixed and
scheduled) the disturbance estimate sets the law's trim offsets ``e0, c_off`` to the
offset-free target (:mod:`auvcas.estimation.target`); other laws only read the estimate.

:func:`simulate_estimated` runs it; the plant side is
:func:`~auvcas.sim.sampled.simulate_realistic`'s, unchanged.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from auvcas.control.base import CONTEXT_LAYOUT, Controller
from auvcas.core._io import atomic_write_text
from auvcas.estimation.kalman import (
    EstimatorDivergence,
    EstimatorName,
    KalmanDesign,
    KalmanFilter,
    kalman_design,
)
from auvcas.estimation.model import AUGMENTED_NAMES, DEFAULT_NOISE, NoiseModel
from auvcas.estimation.sensors import CHANNELS, DEFAULT_SENSORS, DEFAULT_SIGMA, SensorSet
from auvcas.estimation.target import law_offsets, trim_target
from auvcas.sim.closed_loop import (
    ClosedLoop,
    DivergenceError,
    build_closed_loop,
    scenario_controller,
)
from auvcas.sim.sampled import Realism, SampledResult, Sensors, python_sampler, simulate_realistic
from auvcas.sim.scenarios import Scenario

__all__ = [
    "CANCELLING_LAWS",
    "certify_estimated",
    "EstimatedResult",
    "Estimation",
    "EstimatorDiverged",
    "estimator_design",
    "simulate_estimated",
]

#: Laws whose trim offsets ``e0, c_off`` (:func:`~auvcas.control.base.hinf_command`) carry
#: the offset-free target.
CANCELLING_LAWS = ("hinf", "hinf-scheduled")
#: Status of a run whose estimator diverged.
ESTIMATOR_DIVERGED = "diverged (estimator)"


class EstimatorDiverged(DivergenceError):
    """The run's estimator diverged (covariance not finite / not positive definite)."""

    status = ESTIMATOR_DIVERGED


@dataclass(frozen=True, kw_only=True)
class Estimation:
    """Which estimator a run uses.

    Attributes
    ----------
    kind : {"kf", "ekf"}
    sensors : SensorSet
        Measured channels (default depth, pitch, pitch rate).
    noise : NoiseModel
        Process-noise model (:data:`~auvcas.estimation.model.DEFAULT_NOISE`).
    cancel : bool
        The H-inf law regulates about the offset-free target (default True).
    """

    kind: EstimatorName
    sensors: SensorSet = DEFAULT_SENSORS
    noise: NoiseModel = DEFAULT_NOISE
    cancel: bool = True

    def __post_init__(self) -> None:
        if self.kind not in ("kf", "ekf"):
            raise ValueError(f"unknown estimator {self.kind!r}; valid: none, kf, ekf")

    def describe(self) -> str:
        """One line: estimator and sensors."""
        return f"estimator {self.kind} from {self.sensors.describe()}"

    def sensor_noise(self, seed: int = 0) -> Sensors:
        """The loop's :class:`Sensors` with this set's sigmas (others: the defaults)."""
        sigma = list(DEFAULT_SIGMA)
        for c in self.sensors.channels:
            sigma[CHANNELS[c.name]] = c.sigma
        return Sensors(sigma=tuple(sigma), seed=seed)  # type: ignore[arg-type]


@dataclass(frozen=True)
class EstimatedResult(SampledResult):
    """A sampled run with an estimator: the :class:`SampledResult` plus the estimates.

    Attributes
    ----------
    estimator : str
        ``"kf"`` or ``"ekf"``.
    xa_sample : numpy.ndarray, shape (K, 6)
        Corrected estimates ``(w, q, theta, z, d_w, d_q)`` at the sample instants.
    P_sample : numpy.ndarray, shape (K, 6)
        Diagonal of their covariance.
    """

    estimator: str = ""
    xa_sample: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    P_sample: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))

    def estimation_rms(self) -> dict[str, float]:
        """RMS of ``estimate - truth`` of ``w, q, theta, z`` over the samples (SI units)."""
        k = np.round(self.t_sample / self.dt).astype(int)
        err = self.xa_sample[:, :4] - self.x[k]
        rms = np.sqrt(np.mean(err**2, axis=0))
        return {n: float(v) for n, v in zip(AUGMENTED_NAMES[:4], rms, strict=True)}

    def held_estimates(self) -> np.ndarray:
        """Estimates on the ``dt`` grid, each held from its sample to the next, ``(N+1, 6)``."""
        k = np.round(self.t_sample / self.dt).astype(int)
        idx = np.clip(np.searchsorted(k, np.arange(self.t.size), side="right") - 1, 0, None)
        return self.xa_sample[idx]

    def to_csv(self, path):
        """The trajectory columns, then ``w_hat, q_hat, theta_hat, z_hat, d_w_hat, d_q_hat``."""
        data = np.column_stack([self.t, self.x, self.delta, self.z_ref, self.theta_d, self.U,
                                self.held_estimates()])  # fmt: skip
        head = "t,w,q,theta,z,delta,z_ref,theta_d,U," + ",".join(
            f"{n}_hat" for n in AUGMENTED_NAMES
        )
        lines = [head] + [",".join(f"{v:.17g}" for v in row) for row in data]
        return atomic_write_text(path, "\n".join(lines) + "\n")


def estimator_design(sc: Scenario, est: Estimation, control_rate: float) -> KalmanDesign:
    """The filter of ``est`` for the scenario's controller vehicle at its design speed."""
    cl = build_closed_loop(sc, scenario_controller(sc))
    return kalman_design(est.kind, cl.ctx.model, sc.surge, control_rate, est.sensors, est.noise)


def certify_estimated(sc: Scenario, est: Estimation, control_rate: float):
    """The :class:`~auvcas.estimation.certificate.OutputFeedbackCertificate` of the
    scenario's H-inf design (:func:`auvcas.design.policy.design`, as
    :func:`~auvcas.sim.scenarios.resolve_gain`) with ``est`` at ``control_rate`` [Hz]."""
    from auvcas.design.policy import design
    from auvcas.estimation.certificate import output_feedback_certificate
    from auvcas.model.dynamics import DivingPlaneModel

    kw = {}
    if sc.disturbance is not None:
        kw["disturbance"] = sc.disturbance
    if sc.uncertainty is not None:
        kw["uncertainty"] = sc.uncertainty
    r = design(sc.name, sc.plant, **kw)
    K = r.K if sc.gain is None else sc.gain
    model = DivingPlaneModel(sc.controller_vehicle)
    kd = kalman_design(est.kind, model, sc.surge, control_rate, est.sensors, est.noise)
    g, s = sc.guidance, r.system
    return output_feedback_certificate(kd, model, K, g.theta_I, g.K_z, s.B_w, s.C_z, s.D_zw,
                                       r.effort_weight, r.alpha, cancel=est.cancel)  # fmt: skip


class _EstimatingSampler:
    """Sensors -> estimator -> law, one control sample at a time."""

    def __init__(self, cl: ClosedLoop, design: KalmanDesign, est: Estimation, h: float) -> None:
        self._law = python_sampler(cl, h)
        self._filter = KalmanFilter(design)
        self._cl, self._design = cl, design
        self._idx = np.array([c.index for c in est.sensors.channels])
        self._every = est.sensors.every(1.0 / h)
        self._cancel = est.cancel and cl.controller.name in CANCELLING_LAWS
        self._e0 = CONTEXT_LAYOUT.slice("e0")
        self._c_off = CONTEXT_LAYOUT.slice("c_off")
        self._k = 0
        self.xa: list[np.ndarray] = []
        self.P: list[np.ndarray] = []

    def sample(self, t: float, y: np.ndarray, z_ref: float, U: float) -> tuple[float, float]:
        f = self._filter
        due = self._k % self._every == 0
        self._k += 1
        try:
            xa = f.correct(t, np.asarray(y)[self._idx], due).copy()
        except EstimatorDivergence as exc:
            raise EstimatorDiverged(str(exc), exc.time) from None
        self.xa.append(xa)
        self.P.append(np.diag(f.P).copy())
        pc = None
        if self._cancel:
            ctx = self._cl.ctx
            e0, c_off = law_offsets(trim_target(self._design, xa[4:], U), ctx.model, ctx.point, U)
            pc = self._cl.pc.copy()
            pc[self._e0], pc[self._c_off] = e0, c_off
        u, th = self._law.sample(t, xa[:4], z_ref, U, pc=pc)
        if np.isfinite(u):
            try:
                f.predict(t, u, U)
            except EstimatorDivergence as exc:
                raise EstimatorDiverged(str(exc), exc.time) from None
        return u, th


def simulate_estimated(
    scenario: Scenario,
    controller: Controller | None,
    realism: Realism,
    estimation: Estimation,
    backend: str = "rk4",
    dt: float = 0.01,
    duration: float | None = None,
) -> EstimatedResult:
    """Simulate the sampled loop with ``estimation`` between the sensors and the law.

    ``realism`` must have a control rate; its sensors' seed seeds the noise (the sigmas
    are the sensor set's, :meth:`Estimation.sensor_noise`).

    Raises
    ------
    ValueError
        No control rate, an unobservable sensor set, a sensor rate the control rate
        cannot serve.
    EstimatorDiverged
        The estimator's covariance stopped being finite / positive definite (its time).
    auvcas.SimulationError
        The plant diverged, as :func:`~auvcas.sim.sampled.simulate_realistic`.
    """
    if realism.control_rate is None:
        raise ValueError("an estimator needs a control rate (--control-rate)")
    seed = 0 if realism.sensors is None else realism.sensors.seed
    realism = dataclasses.replace(realism, sensors=estimation.sensor_noise(seed))
    cl = build_closed_loop(scenario, controller or scenario_controller(scenario), realism.actuator)
    design = kalman_design(estimation.kind, cl.ctx.model, scenario.surge,
                           realism.control_rate, estimation.sensors, estimation.noise)  # fmt: skip
    sampler = _EstimatingSampler(cl, design, estimation, 1.0 / realism.control_rate)
    res = simulate_realistic(scenario, cl.controller, realism, backend=backend, dt=dt,
                             duration=duration, sampler=sampler)  # fmt: skip
    n = len(res.t_sample)
    fields = {f.name: getattr(res, f.name) for f in dataclasses.fields(res)}
    return EstimatedResult(
        **fields, estimator=estimation.kind, xa_sample=np.array(sampler.xa[:n]),
        P_sample=np.array(sampler.P[:n]),
    )  # fmt: skip
