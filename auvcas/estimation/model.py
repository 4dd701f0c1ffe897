"""The estimators' model: the diving plane augmented with two disturbance states.

The augmented state is ``xa = (w, q, theta, z, d_w, d_q)``: the plant state and two
constant-or-slowly-varying accelerations, ``d_w`` [m/s^2] added to the heave equation
(Eq. 2: a heave force per unit mass, e.g. a buoyancy error) and ``d_q`` [rad/s^2] added
to the pitch equation (Eq. 4: a pitch moment per unit inertia, e.g. a z_G or trim error).
Both are random walks, ``d' = n_d``.  Everything is one CasADi graph with the vehicle
coefficients as a parameter (:func:`auvcas.model.dynamics.model_family`), so the KF's
linearisation, the EKF's prediction and their Jacobians come from the same equations.

Process-noise model (continuous white noise, spectral densities, :class:`NoiseModel`):

* ``w'`` and ``q'`` get unmodelled accelerations ``S_w``, ``S_q``: the model error that is
  not constant (coefficient errors times a changing state, the speed changing under a
  fixed-speed KF);
* ``d_w``, ``d_q`` random walks ``S_dw``, ``S_dq``: how fast a trim error may change.

Discretisation at the control period ``h`` with the input held (ZOH): ``Phi, Gamma`` from
``expm`` of the augmented matrix ``[[A, B, c], [0, 0, 0]] h`` and ``Q_d`` by Van Loan's
method (``expm`` of ``[[-A, S], [0, A^T]] h``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.linalg

from auvcas.model.dynamics import DivingPlaneModel, model_family
from auvcas.model.vehicle import VEHICLE_LAYOUT

__all__ = [
    "AUGMENTED_LABELS",
    "DEFAULT_NOISE",
    "DiscreteModel",
    "NoiseModel",
    "augmented_rhs",
    "discretize",
    "linear_model",
    "rk4_step",
]

#: Augmented state labels with units.
AUGMENTED_LABELS: tuple[str, ...] = (
    "w [m/s]", "q [rad/s]", "theta [rad]", "z [m]", "d_w [m/s^2]", "d_q [rad/s^2]",
)  # fmt: skip
#: Short names of the augmented state (CSV columns get ``_hat``).
AUGMENTED_NAMES: tuple[str, ...] = ("w", "q", "theta", "z", "d_w", "d_q")
N_AUG = 6


@dataclass(frozen=True, kw_only=True)
class NoiseModel:
    """Process-noise spectral densities of the augmented model (continuous white noise).

    Attributes
    ----------
    S_w : float
        Unmodelled heave acceleration [(m/s^2)^2 s].  Default ``(0.01 m/s^2)^2 s``: a
        10 % error on the heave damping at w = 0.1 m/s is ~0.01 m/s^2 on a small AUV.
    S_q : float
        Unmodelled pitch acceleration [(rad/s^2)^2 s].  Default ``(0.01 rad/s^2)^2 s``, the
        same reasoning on the pitch damping at q = 0.05 rad/s.
    S_dw : float
        Random-walk intensity of ``d_w`` [(m/s^2)^2 / s].  Default ``(0.02 m/s^2)^2 / 10 s``:
        a heave trim error of 0.02 m/s^2 (a 0.2 % buoyancy error) may appear within 10 s;
        that sets an estimation time constant of a few seconds, slower than the pitch loop.
    S_dq : float
        Random-walk intensity of ``d_q`` [(rad/s^2)^2 / s].  Default ``(0.02 rad/s^2)^2 /
        10 s``, the same reasoning for a pitch-moment (z_G, trim) error.
    """

    S_w: float = 0.01**2
    S_q: float = 0.01**2
    S_dw: float = 0.02**2 / 10.0
    S_dq: float = 0.02**2 / 10.0

    def __post_init__(self) -> None:
        for name in ("S_w", "S_q", "S_dw", "S_dq"):
            v = float(getattr(self, name))
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"process noise {name} must be finite and > 0, got {v!r}")
            object.__setattr__(self, name, v)

    def S(self) -> np.ndarray:
        """Continuous process-noise covariance of ``xa``, shape (6, 6) (theta, z: none)."""
        return np.diag([self.S_w, self.S_q, 0.0, 0.0, self.S_dw, self.S_dq])


#: The default :class:`NoiseModel`.
DEFAULT_NOISE = NoiseModel()


@functools.cache
def augmented_rhs() -> ca.Function:
    """``f_aug(xa[6], delta, U, v) -> xa_dot[6]``: Eqs. 2-5 plus the disturbances (built once).

    ``v`` is the vehicle coefficient vector (:data:`~auvcas.model.vehicle.VEHICLE_LAYOUT`).
    """
    xa = ca.SX.sym("xa", N_AUG)
    delta, U = ca.SX.sym("delta"), ca.SX.sym("U")
    v = ca.SX.sym("v", VEHICLE_LAYOUT.size)
    xdot = model_family().dynamics(xa[:4], delta, U, v)
    out = ca.vertcat(xdot[0] + xa[4], xdot[1] + xa[5], xdot[2], xdot[3], 0, 0)
    return ca.Function("f_aug", [xa, delta, U, v], [out], ["xa", "delta", "U", "v"], ["xa_dot"])


@functools.cache
def rk4_step() -> ca.Function:
    """``step(xa, delta, U, h, v) -> (xa_next, Phi)``: one classical RK4 step of
    :func:`augmented_rhs` over ``h`` [s], ``delta`` and ``U`` held, and its Jacobian
    ``Phi = d xa_next / d xa`` from the same graph (``ca.jacobian``).  Built once."""
    f = augmented_rhs()
    xa = ca.SX.sym("xa", N_AUG)
    delta, U, h = ca.SX.sym("delta"), ca.SX.sym("U"), ca.SX.sym("h")
    v = ca.SX.sym("v", VEHICLE_LAYOUT.size)
    k1 = f(xa, delta, U, v)
    k2 = f(xa + h / 2 * k1, delta, U, v)
    k3 = f(xa + h / 2 * k2, delta, U, v)
    k4 = f(xa + h * k3, delta, U, v)
    nxt = xa + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function(
        "ekf_step", [xa, delta, U, h, v], [nxt, ca.jacobian(nxt, xa)],
        ["xa", "delta", "U", "h", "v"], ["xa_next", "Phi"], {"cse": True},
    )  # fmt: skip


@dataclass(frozen=True)
class DiscreteModel:
    """``xa+ = Phi xa + Gamma delta + c`` with process noise ``Q`` (one control period).

    Attributes
    ----------
    Phi : numpy.ndarray, shape (6, 6)
    Gamma : numpy.ndarray, shape (6,)
        Stern angle [rad] to state increment.
    c : numpy.ndarray, shape (6,)
        Affine term from the drift at the linearisation point (zero for a neutrally
        buoyant vehicle linearised at the origin).
    Q : numpy.ndarray, shape (6, 6)
        Discrete process-noise covariance (Van Loan).
    A, B : numpy.ndarray
        The continuous matrices it came from, shapes (6, 6) and (6,).
    f0 : numpy.ndarray, shape (6,)
        Continuous drift at the linearisation point.
    h : float
        Control period [s].
    surge : float
        Design speed U [m/s] of the linearisation.
    """

    Phi: np.ndarray
    Gamma: np.ndarray
    c: np.ndarray
    Q: np.ndarray
    A: np.ndarray
    B: np.ndarray
    f0: np.ndarray
    h: float
    surge: float


def linear_model(
    model: DivingPlaneModel, surge: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Continuous ``(A[6x6], B[6], f0[6])`` of :func:`augmented_rhs` at the origin, ``delta = 0``.

    Jacobians by ``ca.jacobian`` of the same graph the EKF uses; the (w, q, theta) block is
    :meth:`~auvcas.model.dynamics.DivingPlaneModel.linearize`'s (Eq. 12).
    """
    xa, d = ca.SX.sym("xa", N_AUG), ca.SX.sym("delta")
    f = augmented_rhs()(xa, d, float(surge), model.coefficients)
    jac = ca.Function("aug_linear", [xa, d], [ca.jacobian(f, xa), ca.jacobian(f, d), f])
    A, B, f0 = (np.asarray(m, dtype=float) for m in jac(np.zeros(N_AUG), 0.0))
    return A, B.ravel(), f0.ravel()


def discretize(
    model: DivingPlaneModel, surge: float, h: float, noise: NoiseModel = DEFAULT_NOISE
) -> DiscreteModel:
    """ZOH discretisation of the linearised augmented model at ``surge`` [m/s] over ``h`` [s].

    ``expm([[A, B, f0], [0, 0, 0]] h) = [[Phi, Gamma, c], [0, I, ...]]``; ``Q = Phi
    int_0^h e^{-As} S e^{-A^T s} ds Phi^T`` by Van Loan (``expm([[-A, S], [0, A^T]] h)``).
    """
    A, B, f0 = linear_model(model, surge)
    n = N_AUG
    M = np.zeros((n + 2, n + 2))
    M[:n, :n], M[:n, n], M[:n, n + 1] = A, B, f0
    E = scipy.linalg.expm(M * h)
    Phi, Gamma, c = E[:n, :n], E[:n, n], E[:n, n + 1]
    V = np.zeros((2 * n, 2 * n))
    V[:n, :n], V[:n, n:], V[n:, n:] = -A, noise.S(), A.T
    EV = scipy.linalg.expm(V * h)
    Q = EV[n:, n:].T @ EV[:n, n:]
    Q = (Q + Q.T) / 2
    return DiscreteModel(Phi=Phi, Gamma=Gamma, c=c, Q=Q, A=A, B=B, f0=f0, h=float(h),
                         surge=float(surge))  # fmt: skip
