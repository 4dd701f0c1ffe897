"""The offset-free target: the trim at which the estimator's model is at rest at depth.

With the disturbance estimate ``d = (d_w, d_q)`` the estimator's model is at rest at the
commanded depth when ``w' = q' = z' = 0`` with ``q = 0``: three equations in the trim
``(w0, theta0, delta0)``.  A law that regulates about that trim (``delta = delta0 + K (e -
e0) - ...``, :func:`law_offsets`) has the commanded depth as an equilibrium whatever ``d``
is; the estimator's steady state has zero innovation, so the depth estimate equals the
measured depth there -- offset-free tracking (the disturbance-model argument of
offset-free MPC), for any plant error the random-walk states can absorb.

The target uses the estimator's own model: the KF's linearisation at the design speed,
or the EKF's nonlinear equations at the measured speed.  It is solved by Newton steps on
the three equations (:func:`trim_target`), exact in one step for the KF.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from auvcas.estimation.kalman import KalmanDesign
from auvcas.estimation.model import augmented_rhs
from auvcas.model.dynamics import DivingPlaneModel, model_family
from auvcas.model.vehicle import VEHICLE_LAYOUT

__all__ = ["Target", "law_offsets", "trim_target"]

#: Newton steps of the nonlinear trim (quadratic convergence from the origin: the trims of
#: interest, |theta0| < 0.3 rad, converge to round-off in 3-4 steps).
NEWTON_STEPS = 6


@dataclass(frozen=True)
class Target:
    """The trim of the estimator's model at depth.

    Attributes
    ----------
    w0 : float
        Heave velocity [m/s].
    theta0 : float
        Pitch [rad].
    delta0 : float
        Stern angle [rad] (not saturated).
    """

    w0: float
    theta0: float
    delta0: float


@functools.cache
def _newton() -> ca.Function:
    """``trim_newton(d[2], U, v) -> u[3]``: :data:`NEWTON_STEPS` Newton steps from the origin
    on the EKF model's trim equations, unrolled in one graph (one call per sample)."""
    d, U, v = ca.SX.sym("d", 2), ca.SX.sym("U"), ca.SX.sym("v", VEHICLE_LAYOUT.size)
    us = ca.SX.sym("u", 3)
    xa = ca.vertcat(us[0], 0, us[1], 0, d)
    r = augmented_rhs()(xa, us[2], U, v)[[0, 1, 3]]
    step = ca.Function("trim_step", [us, d, U, v], [us - ca.solve(ca.jacobian(r, us), r)])
    u = ca.DM.zeros(3)
    u = ca.SX(u)
    for _ in range(NEWTON_STEPS):
        u = step(u, d, U, v)
    return ca.Function("trim_newton", [d, U, v], [u], ["d", "U", "v"], ["u"], {"cse": True})


@functools.cache
def _offsets() -> ca.Function:
    """``law_offsets(w0, theta0, delta0, U, point[3], v) -> (e0[3], c_off)`` (one graph)."""
    w0, th0, d0, U = (ca.SX.sym(n) for n in ("w0", "theta0", "delta0", "U"))
    point, v = ca.SX.sym("point", 3), ca.SX.sym("v", VEHICLE_LAYOUT.size)
    fam = model_family()
    A, B = fam.jacobians(point, 0, U, v)
    x3 = ca.vertcat(w0, 0, th0)
    f = fam.drift(x3, U, v) - ca.mtimes(A, x3)
    e0 = ca.vertcat(w0, 0, th0 - ca.atan(w0 / U))
    c_off = d0 + ca.dot(B, f) / ca.dot(B, B)
    return ca.Function("law_offsets", [w0, th0, d0, U, point, v], [e0, c_off])


def trim_target(design: KalmanDesign, d: np.ndarray, U: float) -> Target:
    """The trim ``(w0, theta0, delta0)`` with disturbance ``d = (d_w, d_q)`` at speed ``U``.

    KF: the affine model ``A xa + B delta + f0`` at the design speed, solved exactly.
    EKF: :data:`NEWTON_STEPS` Newton steps from the origin on the nonlinear equations at
    ``U``, the Jacobian by ``ca.jacobian`` of the same graph.
    """
    if design.kind == "kf":
        m = design.model
        rows = [0, 1, 3]
        J = np.column_stack([m.A[rows, 0], m.A[rows, 2], m.B[rows]])
        r0 = m.A[rows, 4:] @ np.asarray(d, dtype=float) + m.f0[rows]
        u = -np.linalg.solve(J, r0)
    else:
        u = np.asarray(_newton()(d, U, design.vehicle_coefficients), dtype=float).ravel()
    return Target(w0=float(u[0]), theta0=float(u[1]), delta0=float(u[2]))


def law_offsets(
    target: Target, model: DivingPlaneModel, point: tuple[float, float, float], U: float
) -> tuple[np.ndarray, float]:
    """``(e0, c_off)`` of the H-inf law about ``target`` (:func:`auvcas.control.base.hinf_command`).

    The law is ``K (e - e0) - B(U)+ f(x) + c_off`` with ``f = F - A(U) x`` for the
    controller's model linearised at its design ``point``.  At the trim state ``x0 = (w0,
    0, theta0, z_ref)`` the guidance gives ``e = (w0, 0, theta0 - atan(w0 / U))``; with
    ``e0`` that value and ``c_off = delta0 + B(U)+ f(x0)`` the command at ``x0`` is
    ``delta0``: the trim is an equilibrium of the loop.
    """
    e0, c_off = _offsets()(target.w0, target.theta0, target.delta0, U, np.asarray(point),
                           model.coefficients)  # fmt: skip
    return np.asarray(e0, dtype=float).ravel(), float(c_off)
