"""The output-feedback certificate: the sampled loop plant + law + estimator, linearised.

The loop is closed at the design speed ``U`` and point (origin) and discretised at the
control period ``h`` (ZOH, ``expm``).  Its state is the plant ``x = (w, q, theta, z)`` and
the estimator's prior ``xa^- = (w, q, theta, z, d_w, d_q)^-``; its input the design's
disturbance ``w_d`` (``B_w`` on the (w, q, theta) rows, held over the period); its output
the design's certified output ``z_p = [C_z x + D_zw w_d; rho u]``.  One sample:

``xa = (I - L C) xa^- + L C_x x``  (correction with the steady-state gain ``L``),
``u = K T4 xa[:4] + K_d xa[4:]``  (the H-inf law: ``e = T4 x`` the linearised guidance error
with the depth term, ``K_d`` the derivative of the offset-free trim offsets),
``x+ = Phi x + Gamma u + E w_d``, ``xa^-+ = Phi_a xa + Gamma_a u``.

It must be Schur-stable.  :func:`discrete_hinf_norm` (a frequency sweep of the unit circle
refined by golden-section search) gives its H-inf norm from ``w_d`` to ``z_p``, reported
beside the same discrete loop with the true state fed back and the design's continuous
alpha: the cost of the sensors not measuring every state, as a number.  The EKF
linearised at the design point is the KF (its RK4 step differs from ``expm`` by
``O((h |A|)^5)``), so one certificate serves both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from auvcas.estimation.kalman import KalmanDesign
from auvcas.estimation.model import N_AUG
from auvcas.estimation.target import law_offsets, trim_target
from auvcas.model.dynamics import DivingPlaneModel

__all__ = ["OutputFeedbackCertificate", "discrete_hinf_norm", "output_feedback_certificate"]

#: Frequencies of the unit-circle sweep before refinement.
N_SWEEP = 4000


def _sigma(A, B, C, D, z: complex) -> float:
    G = C @ np.linalg.solve(z * np.eye(A.shape[0]) - A, B) + D
    return float(np.linalg.svd(G, compute_uv=False)[0])


def discrete_hinf_norm(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, h: float):
    """``max_w sigma_max(C (e^{jwh} I - A)^-1 B + D)`` over ``[0, pi/h]`` and its frequency.

    ``inf`` when ``A`` is not Schur.  A log-spaced sweep of :data:`N_SWEEP` points plus the
    Nyquist frequency, then golden-section refinement (60 steps) around the best point:
    the peak is found to ~1e-10 relative when the sweep brackets it, which a resonance
    narrower than the grid spacing (relative 0.5 %) could escape.

    Returns
    -------
    norm : float
    omega : float
        Frequency of the peak [rad/s].
    """
    if np.max(np.abs(np.linalg.eigvals(A))) >= 1.0:
        return float("inf"), float("nan")
    wn = np.pi / h
    ws = np.concatenate([[0.0], np.geomspace(1e-5 * wn, wn, N_SWEEP)])
    vals = np.array([_sigma(A, B, C, D, np.exp(1j * w * h)) for w in ws])
    i = int(np.argmax(vals))
    lo, hi = ws[max(i - 1, 0)], ws[min(i + 1, ws.size - 1)]
    g = (np.sqrt(5.0) - 1.0) / 2.0
    a, b = lo, hi
    for _ in range(60):
        c, d = b - g * (b - a), a + g * (b - a)
        if _sigma(A, B, C, D, np.exp(1j * c * h)) >= _sigma(A, B, C, D, np.exp(1j * d * h)):
            b = d
        else:
            a = c
    wm = (a + b) / 2
    vm = _sigma(A, B, C, D, np.exp(1j * wm * h))
    if vm >= vals[i]:
        return vm, float(wm)
    return float(vals[i]), float(ws[i])


@dataclass(frozen=True)
class OutputFeedbackCertificate:
    """Evidence that the output-feedback loop is stable, and its disturbance gain.

    Attributes
    ----------
    schur : bool
        All eigenvalues of the loop strictly inside the unit circle.
    spectral_radius : float
    eigenvalues : numpy.ndarray of complex
        Of the (4 + 6)-state loop matrix.
    hinf_output_feedback : float
        Discrete H-inf norm ``w_d -> z_p`` of the loop with the estimator.
    hinf_state_feedback : float
        The same with the true state fed back (no estimator; disturbance not cancelled).
    alpha : float
        The state-feedback design's certified continuous bound.
    omega_peak : float
        Frequency of the output-feedback peak [rad/s].
    control_rate : float
        [Hz].
    sensors : str
    """

    schur: bool
    spectral_radius: float
    eigenvalues: np.ndarray
    hinf_output_feedback: float
    hinf_state_feedback: float
    alpha: float
    omega_peak: float
    control_rate: float
    sensors: str

    def to_dict(self) -> dict:
        """JSON form (eigenvalue moduli only)."""
        return {
            "schur": self.schur, "spectral_radius": self.spectral_radius,
            "hinf_output_feedback": self.hinf_output_feedback,
            "hinf_state_feedback": self.hinf_state_feedback, "alpha": self.alpha,
            "omega_peak_rad_s": self.omega_peak, "control_rate_hz": self.control_rate,
            "sensors": self.sensors,
        }  # fmt: skip


def _offset_gain(design: KalmanDesign, model: DivingPlaneModel, K: np.ndarray, U: float):
    """``K_d``: derivative of ``-K e0 + c_off`` in ``d`` (central differences, step 1e-6;
    the KF target is affine in d, so the difference is exact up to round-off)."""

    def u_off(d):
        e0, c = law_offsets(trim_target(design, d, U), model, (0.0, 0.0, 0.0), U)
        return -K @ e0 + c

    eps = 1e-6
    return np.array([(u_off(e) - u_off(-e)) / (2 * eps) for e in np.eye(2) * eps])


def output_feedback_certificate(
    design: KalmanDesign,
    model: DivingPlaneModel,
    K: np.ndarray,
    theta_I: float,
    K_z: float,
    B_w: np.ndarray,
    C_z: np.ndarray,
    D_zw: np.ndarray,
    effort_weight: float,
    alpha: float,
    cancel: bool = True,
) -> OutputFeedbackCertificate:
    """Certify the linearised output-feedback loop of ``design`` and gain ``K`` (1x3).

    Parameters
    ----------
    B_w : array_like, shape (3, n_w)
        Disturbance input of the design (Eq. 19 ``D_i``) on (w, q, theta).
    C_z, D_zw : array_like
        The design's certified output on (w, q, theta), shapes (p, 3), (p, n_w); rows
        beyond the first ``C_z.shape[0] - 1`` that are the effort channel are rebuilt from
        ``u`` when ``effort_weight > 0`` (pass the design's ``C_z`` as is).
    """
    m = design.model
    U, h = m.surge, m.h
    K = np.asarray(K, dtype=float).reshape(3)
    B_w, C_z, D_zw = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (B_w, C_z, D_zw))
    if effort_weight > 0:  # the last row is rho K T x: rebuilt as rho u below
        C_z, D_zw = C_z[:-1], D_zw[:-1]
    n_w = B_w.shape[1]
    A4, B4 = m.A[:4, :4], m.B[:4]
    M = np.zeros((4 + 1 + n_w, 4 + 1 + n_w))
    M[:4, :4], M[:4, 4], M[:3, 5:] = A4, B4, B_w
    E = scipy.linalg.expm(M * h)
    Phi, Gam, Ew = E[:4, :4], E[:4, 4], E[:4, 5:]
    T4 = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [-1 / U, 0, 1, -theta_I * K_z]], dtype=float)
    Kx = K @ T4
    Kd = _offset_gain(design, model, K, U) if cancel else np.zeros(2)
    Fu = np.concatenate([Kx, Kd])  # u = Fu xa (corrected estimate)
    L, Ca = design.L, design.C
    Cx = Ca[:, :4]
    # corrected estimate xa = Lx x + Le xa^-
    Lx, Le = L @ Cx, np.eye(N_AUG) - L @ Ca
    Acl = np.block([
        [Phi + np.outer(Gam, Fu @ Lx), np.outer(Gam, Fu @ Le)],
        [(m.Phi + np.outer(m.Gamma, Fu)) @ Lx, (m.Phi + np.outer(m.Gamma, Fu)) @ Le],
    ])  # fmt: skip
    Bcl = np.vstack([Ew, np.zeros((N_AUG, n_w))])
    Cp = np.hstack([C_z, np.zeros((C_z.shape[0], 1))])  # on (w, q, theta, z)
    Ccl, Dcl = np.hstack([Cp, np.zeros((Cp.shape[0], N_AUG))]), D_zw
    Csf, Dsf = Cp, D_zw
    if effort_weight > 0:
        Ccl = np.vstack([Ccl, effort_weight * np.concatenate([Fu @ Lx, Fu @ Le])])
        Dcl = np.vstack([Dcl, np.zeros((1, n_w))])
        Csf = np.vstack([Cp, effort_weight * Kx])
        Dsf = np.vstack([Dsf, np.zeros((1, n_w))])
    eig = np.linalg.eigvals(Acl)
    rho = float(np.max(np.abs(eig)))
    hof, wpk = discrete_hinf_norm(Acl, Bcl, Ccl, Dcl, h)
    hsf, _ = discrete_hinf_norm(Phi + np.outer(Gam, Kx), Ew, Csf, Dsf, h)
    return OutputFeedbackCertificate(
        schur=rho < 1.0, spectral_radius=rho, eigenvalues=eig, hinf_output_feedback=hof,
        hinf_state_feedback=hsf, alpha=float(alpha), omega_peak=wpk, control_rate=1.0 / h,
        sensors=design.sensors.describe(),
    )  # fmt: skip
