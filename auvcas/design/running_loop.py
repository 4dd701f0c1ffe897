"""The loop that runs: (w, q, theta, z) with the Theorem-1 guidance closed, linearised.

The LMIs of :mod:`auvcas.design.lmi` certify the inner loop ``A + B K T`` on
``x = (w, q, theta)``: the guidance's depth term ``theta_I tanh(K_z (z - z_D))`` is not in
it.  The controller that flies (:class:`auvcas.control.hinf.HinfController`) closes that
term as well, so the loop that runs has a fourth state, the depth error ``z - z_D``, and
a gain whose inner loop is Hurwitz can still leave the running loop unstable (the paper's
Theorem 4 at its printed alpha = 167.8 does: ``A + B K T`` has max Re -0.050, the running
loop +0.0069 +- 2.0j).  This module writes the running loop's Jacobian at the design point
and checks it; every certificate of a gain that flies with guidance includes it.

Linearisation at the design point ``(w0, q0, theta0)``, surge ``U``, at depth (``z = z_D``):

- plant (Eq. 12): ``(w, q, theta)' = A dx + B d_delta`` with ``A, B`` of the design plant;
  the law's cancellation ``- B+ (F(x) - A x)`` has zero Jacobian there, since ``A`` is
  the Jacobian of ``F`` at the point;
- depth (Eq. 3): ``z' = w cos(theta) - U sin(theta)``, so
  ``dz' = cos(theta0) dw - (w0 sin(theta0) + U cos(theta0)) dtheta``;
- law (Eqs. 9-10, 15): ``delta = K e``, ``e = (w, q, theta - theta_D)``,
  ``theta_D = theta_I tanh(K_z (z - z_D)) + atan(w / U)``, so
  ``de = E dx`` with ``E = [[1, 0, 0, 0], [0, 1, 0, 0], [-U / (U^2 + w0^2), 0, 1, -theta_I K_z]]``.

The running loop is ``A_run = [[A, 0], [c_z, 0]] + [B; 0] K E`` (4 x 4).  The stern limit
is taken as inactive at the point (a trim inside the limits), the surge as constant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvcas.core.names import DEFAULT_K_Z, DEFAULT_THETA_I
from auvcas.design.certificate import ClosedLoopSystem, LoopCheck, hinf_norm

__all__ = [
    "RUNNING_LOOP",
    "UNSTABLE_RUNNING_LOOP",
    "RunningLoopGuidance",
    "error_jacobian",
    "max_stable_period",
    "running_loop_check",
    "running_loop_matrix",
    "running_loop_system",
]

#: Name of the running loop in certificates (:attr:`LoopCheck.name`, ``Certificate.loops``).
RUNNING_LOOP = "running loop (w, q, theta, z)"
#: Status of a design refused because its running loop is not Hurwitz.
UNSTABLE_RUNNING_LOOP = "unstable-running-loop"


@dataclass(frozen=True, kw_only=True)
class RunningLoopGuidance:
    """The guidance numbers the running loop depends on (Eq. 15).

    Attributes
    ----------
    theta_I : float
        Maximum approach angle [rad] (default the simulation's, 0.1).
    K_z : float
        Backstepping gain [1/m] (paper: 0.4).
    """

    theta_I: float = DEFAULT_THETA_I
    K_z: float = DEFAULT_K_Z

    def __post_init__(self) -> None:
        for name in ("theta_I", "K_z"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")

    @classmethod
    def of(cls, guidance: Any) -> RunningLoopGuidance:
        """From anything with ``theta_I`` and ``K_z`` (e.g. a control ``Guidance``), or None."""
        if guidance is None:
            return cls()
        if isinstance(guidance, cls):
            return guidance
        return cls(theta_I=float(guidance.theta_I), K_z=float(guidance.K_z))


def error_jacobian(surge: float, point: Any, guidance: RunningLoopGuidance) -> np.ndarray:
    """``E = d e / d (w, q, theta, z)`` at the point and at depth (module docstring), (3, 4)."""
    U = float(surge)
    w0 = float(np.asarray(point, dtype=float)[0])
    return np.array(
        [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [-U / (U * U + w0 * w0), 0.0, 1.0, -guidance.theta_I * guidance.K_z],
        ]
    )


def _open_loop(plant: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A4, B4, E)``-free pieces: the 4-state open loop ``A4``, ``B4`` at the plant's point."""
    A = np.asarray(plant.A, dtype=float)
    B = np.asarray(plant.B, dtype=float).reshape(3, -1)
    U = float(plant.surge)
    w0, _, th0 = (float(v) for v in np.asarray(getattr(plant, "point", (0.0, 0.0, 0.0))))
    A4 = np.zeros((4, 4))
    A4[:3, :3] = A
    A4[3, 0] = math.cos(th0)
    A4[3, 2] = -(w0 * math.sin(th0) + U * math.cos(th0))
    B4 = np.vstack([B, np.zeros((1, B.shape[1]))])
    return A4, B4, np.asarray(getattr(plant, "point", (0.0, 0.0, 0.0)), dtype=float)


def running_loop_matrix(plant: Any, K: Any, guidance: Any = None) -> np.ndarray:
    """``A_run`` (4 x 4) of the loop that runs, in ``(w, q, theta, z - z_D)`` [1/s].

    Parameters
    ----------
    plant : LinearPlant
        Design plant (``A, B, surge, point``) the gain was designed for.
    K : array_like, 3 entries
        Gain of ``delta = K e`` (guidance-error coordinates).
    guidance : RunningLoopGuidance or object with ``theta_I, K_z``, optional
        Default :class:`RunningLoopGuidance` (the simulation's defaults).
    """
    g = RunningLoopGuidance.of(guidance)
    A4, B4, point = _open_loop(plant)
    Km = np.asarray(K, dtype=float).reshape(1, 3)
    return A4 + B4 @ Km @ error_jacobian(plant.surge, point, g)


def running_loop_system(
    plant: Any,
    K: Any,
    B_w: Any,
    C_z: Any,
    D_zw: Any,
    *,
    effort_weight: float = 0.0,
    guidance: Any = None,
) -> ClosedLoopSystem:
    """The running loop with its performance channel, as a :class:`ClosedLoopSystem`.

    The disturbance enters the (w, q, theta) rows (``B_w`` padded with a zero depth row);
    the output is the pitch rows of ``C_z`` (padded with a zero depth column) and, with
    ``effort_weight`` rho > 0, ``rho delta = rho K E dx`` (the effort row then depends on
    the depth error too).

    Parameters
    ----------
    plant : LinearPlant
        Design plant.
    K : array_like, 3 entries
        Gain.
    B_w, C_z, D_zw : array_like
        The inner loop's channel (``C_z`` may already carry the effort row: only its first
        ``C_z.shape[0] - (1 if effort_weight else 0)`` rows are taken as the plant output).
    effort_weight : float
        rho >= 0.
    guidance : optional
        As in :func:`running_loop_matrix`.
    """
    g = RunningLoopGuidance.of(guidance)
    A_run = running_loop_matrix(plant, K, g)
    Bw = np.asarray(B_w, dtype=float)
    Cz = np.atleast_2d(np.asarray(C_z, dtype=float))
    Dzw = np.atleast_2d(np.asarray(D_zw, dtype=float))
    p = Cz.shape[0] - (1 if effort_weight else 0)
    C4 = np.hstack([Cz[:p], np.zeros((p, 1))])
    D4 = Dzw[:p]
    if effort_weight:
        _, _, point = _open_loop(plant)
        row = (
            effort_weight
            * np.asarray(K, float).reshape(1, 3)
            @ error_jacobian(plant.surge, point, g)
        )
        C4 = np.vstack([C4, row])
        D4 = np.vstack([D4, np.zeros((1, D4.shape[1]))])
    return ClosedLoopSystem(
        A_cl=A_run, B_w=np.vstack([Bw, np.zeros((1, Bw.shape[1]))]), C_z=C4, D_zw=D4,
        loop=RUNNING_LOOP,
    )  # fmt: skip


def running_loop_check(system: ClosedLoopSystem) -> LoopCheck:
    """Eigenvalues and H-infinity norm of the running loop (``inf`` when not Hurwitz).

    The norm is reported, not bounded: alpha bounds the inner loop the LMI is about.  What
    the running loop must satisfy is that it is Hurwitz.
    """
    return LoopCheck(
        name=system.loop,
        eigenvalues=np.linalg.eigvals(system.A_cl).astype(complex),
        hinf=hinf_norm(system.A_cl, system.B_w, system.C_z, system.D_zw),
    )


def _sampled_spectral_radius(A: np.ndarray, B: np.ndarray, F: np.ndarray, period: float) -> float:
    """``max |eig(Phi + Gamma F)|`` under ``u_k = F x_k`` held for ``period`` [s]."""
    from scipy.linalg import expm

    n, m = A.shape[0], B.shape[1]
    M = expm(np.block([[A, B], [np.zeros((m, n + m))]]) * period)
    return float(np.max(np.abs(np.linalg.eigvals(M[:n, :n] + M[:n, n:] @ F))))


def max_stable_period(
    plant: Any,
    K: Any,
    guidance: Any = None,
    *,
    servo_tau: float | None = None,
    longest: float = 10.0,
    rtol: float = 1e-6,
) -> float:
    """Largest sample period [s] up to which the sampled running loop stays stable.

    The law samples ``(w, q, theta, z)`` every ``T`` seconds and holds ``delta = K E x_k``
    (zero-order hold, no computation delay) on the running loop of
    :func:`running_loop_matrix`; with ``servo_tau`` the held command drives a first-order
    servo ``delta' = (delta_cmd - delta) / tau`` (its rate limit, a nonlinearity, is left
    out).  The discrete loop ``Phi(T) + Gamma(T) F`` is stable while its spectral radius is
    below 1; the period is found by a logarithmic scan from 1 ms, then bisection on the
    first crossing (to ``rtol`` relative).  The faster the rate above ``1 / T``, the more
    of the continuous design's margin is left.

    Returns
    -------
    float
        The period [s] (``longest`` when no crossing is found up to it; 0 when the
        continuous-time running loop itself is unstable).
    """
    g = RunningLoopGuidance.of(guidance)
    A4, B4, point = _open_loop(plant)
    F = np.asarray(K, dtype=float).reshape(1, 3) @ error_jacobian(plant.surge, point, g)
    if servo_tau is not None:
        tau = float(servo_tau)
        A = np.block([[A4, B4], [np.zeros((1, 4)), -np.eye(1) / tau]])
        B = np.vstack([np.zeros((4, 1)), [[1.0 / tau]]])
        F = np.hstack([F, [[0.0]]])
    else:
        A, B = A4, B4
    if np.max(np.linalg.eigvals(A + B @ F).real) >= 0:
        return 0.0
    periods = np.geomspace(1e-3, longest, 200)
    prev = 0.0
    for T in periods:
        if _sampled_spectral_radius(A, B, F, float(T)) >= 1.0:
            lo, hi = prev, float(T)
            while hi - lo > rtol * hi:
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if _sampled_spectral_radius(A, B, F, mid) < 1.0 else (lo, mid)
            return lo
        prev = float(T)
    return float(longest)
