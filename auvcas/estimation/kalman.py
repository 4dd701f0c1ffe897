"""Discrete Kalman filter (``kf``) and extended Kalman filter (``ekf``) of the augmented model.

Both run at the control rate in the order of the sampled-data loop: at sample ``t_k`` the
filter *corrects* its prior with the measurement ``y_k`` of the sensor set (the channels
due at that sample), the law reads the corrected estimate, then the filter *predicts* to
``t_(k+1)`` with the command held over the period.

* ``kf`` predicts with the ZOH discretisation at the design speed
  (:func:`auvcas.estimation.model.discretize`), its covariance the Riccati recursion;
  :func:`kalman_design` also returns the steady-state gain.
* ``ekf`` predicts with one RK4 step of the nonlinear augmented model at the measured
  ``U(t)`` (:func:`auvcas.estimation.model.rk4_step`), ``Phi`` its Jacobian from the same
  CasADi graph; the process noise is the design's ``Q``.

A covariance that stops being finite and positive definite raises
:class:`EstimatorDivergence`.  :func:`observability` refuses a sensor set that leaves the
augmented state unobservable and names the unobservable direction.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from auvcas.core.errors import SimulationError
from auvcas.core.names import ESTIMATOR_NAMES
from auvcas.estimation.model import (
    AUGMENTED_LABELS,
    DEFAULT_NOISE,
    N_AUG,
    DiscreteModel,
    NoiseModel,
    discretize,
    rk4_step,
)
from auvcas.estimation.sensors import DEFAULT_SENSORS, SensorSet
from auvcas.model.dynamics import DivingPlaneModel

__all__ = [
    "ESTIMATORS",
    "EstimatorDivergence",
    "EstimatorName",
    "KalmanDesign",
    "KalmanFilter",
    "kalman_design",
    "observability",
]

EstimatorName = Literal["kf", "ekf"]
#: The estimators, and ``none`` (the law reads the measured or true state).
ESTIMATORS: tuple[str, ...] = ESTIMATOR_NAMES
#: Initial standard deviations of the augmented state ``(w, q, theta, z, d_w, d_q)``: the
#: vehicle starts near rest (0.1 m/s, 0.05 rad/s), pitch and depth within 0.1 rad and 10 m
#: (the first measurement fixes them), a trim error within 0.1 m/s^2 and 0.05 rad/s^2.
P0_SIGMA = (0.1, 0.05, 0.1, 10.0, 0.1, 0.05)


class EstimatorDivergence(SimulationError):
    """The estimator's covariance stopped being finite and positive definite.

    Attributes
    ----------
    time : float
        Sample time at which it was seen [s].
    """

    def __init__(self, message: str, time: float) -> None:
        super().__init__(message)
        self.time = time


def _augmented_C(sensors: SensorSet) -> np.ndarray:
    return np.hstack([sensors.C, np.zeros((len(sensors.channels), 2))])


def _describe_direction(v: np.ndarray) -> str:
    v = v / v[np.argmax(np.abs(v))]
    terms = [f"{c:+.3g} {lab}" for c, lab in zip(v, AUGMENTED_LABELS, strict=True) if abs(c) > 1e-6]
    return " ".join(terms).lstrip("+")


def observability(Phi: np.ndarray, C: np.ndarray, names: tuple[str, ...] = ()) -> None:
    """Refuse an unobservable pair ``(Phi, C)`` of the augmented model.

    The observability matrix ``[C; C Phi; ...; C Phi^5]`` is scaled column-wise and its
    numerical rank taken with a relative tolerance of 1e-9 (its singular values on the
    default sets are >= 1e-4 of the largest).

    Raises
    ------
    ValueError
        One line naming the sensor set and an unobservable direction of
        ``(w, q, theta, z, d_w, d_q)``.
    """
    obs = np.vstack([C @ np.linalg.matrix_power(Phi, k) for k in range(N_AUG)])
    scale = np.linalg.norm(obs, axis=0)
    scale[scale == 0] = 1.0
    _, s, Vt = np.linalg.svd(obs / scale)
    rank = int(np.sum(s > 1e-9 * s[0]))
    if rank < N_AUG:
        v = Vt[-1] / scale
        raise ValueError(
            f"sensors {','.join(names) or '?'} leave the augmented state unobservable "
            f"(rank {rank} of {N_AUG}); unobservable direction: {_describe_direction(v)}"
        )


@dataclass(frozen=True)
class KalmanDesign:
    """A Kalman filter of the augmented model, with its steady state as evidence.

    Attributes
    ----------
    kind : {"kf", "ekf"}
    model : DiscreteModel
        The design-speed discretisation (the KF's prediction; the EKF's ``Q``).
    sensors : SensorSet
    C : numpy.ndarray, shape (n_y, 6)
        Measurement matrix of the augmented state.
    R : numpy.ndarray, shape (n_y, n_y)
        Measurement-noise covariance.
    P : numpy.ndarray, shape (6, 6)
        Steady-state *prior* covariance (one period ahead), by iterating the Riccati
        recursion to convergence (not by a DARE solver, so that a test can check it
        against one).
    L : numpy.ndarray, shape (6, n_y)
        Steady-state gain of the correction ``x+ = x- + L (y - C x-)``.
    iterations : int
        Riccati iterations until the relative change fell below 1e-14.
    vehicle_coefficients : numpy.ndarray
        The estimator's vehicle (its design vehicle) for the EKF prediction.
    """

    kind: str
    model: DiscreteModel
    sensors: SensorSet
    C: np.ndarray
    R: np.ndarray
    P: np.ndarray
    L: np.ndarray
    iterations: int
    vehicle_coefficients: np.ndarray = field(repr=False)


def kalman_design(
    kind: EstimatorName,
    model: DivingPlaneModel,
    surge: float,
    control_rate: float,
    sensors: SensorSet = DEFAULT_SENSORS,
    noise: NoiseModel = DEFAULT_NOISE,
) -> KalmanDesign:
    """Design the ``kind`` filter for ``model`` at ``surge`` [m/s] and ``control_rate`` [Hz].

    Raises
    ------
    ValueError
        Unknown kind, a sensor rate the control rate cannot serve, or an unobservable
        sensor set (the direction is named).
    """
    if kind not in ("kf", "ekf"):
        raise ValueError(f"unknown estimator {kind!r}; valid: {', '.join(ESTIMATORS)}")
    sensors.every(control_rate)
    dm = discretize(model, surge, 1.0 / control_rate, noise)
    C, R = _augmented_C(sensors), sensors.R
    observability(dm.Phi, C, sensors.names)
    P = np.diag(np.square(P0_SIGMA))
    it = 0
    while it < 200000:
        it += 1
        S = C @ P @ C.T + R
        K = np.linalg.solve(S, C @ P).T  # P C^T S^-1
        Pn = dm.Phi @ (P - K @ C @ P) @ dm.Phi.T + dm.Q
        Pn = (Pn + Pn.T) / 2
        done = np.max(np.abs(Pn - P)) <= 1e-14 * np.max(np.abs(Pn))
        P = Pn
        if done:
            break
    L = np.linalg.solve(C @ P @ C.T + R, C @ P).T
    return KalmanDesign(kind=kind, model=dm, sensors=sensors, C=C, R=R, P=P, L=L,
                        iterations=it, vehicle_coefficients=model.coefficients)  # fmt: skip


class KalmanFilter:
    """The running filter of a :class:`KalmanDesign` (time-varying covariance).

    ``correct(t, y, due)`` then ``predict(t, delta, U)`` each sample; ``xa`` is the estimate
    ``(w, q, theta, z, d_w, d_q)`` and ``P`` its covariance.
    """

    def __init__(self, design: KalmanDesign, xa0: np.ndarray | None = None) -> None:
        self.design = design
        self.xa = np.zeros(N_AUG) if xa0 is None else np.asarray(xa0, dtype=float).copy()
        self.P = np.diag(np.square(P0_SIGMA))
        self._step = rk4_step() if design.kind == "ekf" else None

    def _check(self, t: float) -> None:
        P = self.P
        ok = bool(np.all(np.isfinite(P)) and np.all(np.isfinite(self.xa)))
        if ok:
            try:
                np.linalg.cholesky(P)
            except np.linalg.LinAlgError:
                ok = False
        if not ok:
            raise EstimatorDivergence(
                f"estimator diverged (covariance not finite or not positive definite) at "
                f"t = {t:.6g} s",
                t,
            )

    def correct(self, t: float, y: np.ndarray, due: np.ndarray | None = None) -> np.ndarray:
        """Measurement update with ``y`` (one value per sensor channel; ``due``: mask of
        the channels measured at this sample, default all).  Joseph form.  Returns ``xa``."""
        d = self.design
        rows = np.arange(len(y)) if due is None else np.flatnonzero(due)
        if rows.size:
            C, R = d.C[rows], d.R[np.ix_(rows, rows)]
            S = C @ self.P @ C.T + R
            K = np.linalg.solve(S, C @ self.P).T
            self.xa = self.xa + K @ (np.asarray(y, dtype=float)[rows] - C @ self.xa)
            IKC = np.eye(N_AUG) - K @ C
            self.P = IKC @ self.P @ IKC.T + K @ R @ K.T
            self._check(t)
        return self.xa

    def predict(self, t: float, delta: float, U: float) -> None:
        """Time update over one period with ``delta`` [rad] held at speed ``U`` [m/s]."""
        m = self.design.model
        if self._step is None:
            self.xa = m.Phi @ self.xa + m.Gamma * delta + m.c
            Phi = m.Phi
        else:
            nxt, J = self._step(self.xa, delta, U, m.h, self.design.vehicle_coefficients)
            self.xa = np.asarray(nxt, dtype=float).ravel()
            Phi = np.asarray(J, dtype=float)
        P = Phi @ self.P @ Phi.T + m.Q
        self.P = (P + P.T) / 2
        self._check(t + m.h)
