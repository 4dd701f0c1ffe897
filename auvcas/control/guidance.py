"""Backstepping depth guidance of the paper's Theorem 1 (Eq. 15).

``theta_D = theta_I * tanh(K_z * (z - z_D)) + atan(w / U)`` turns the depth error into a
desired pitch.  Works on floats, numpy arrays and CasADi symbols alike.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca

from auvcas.core._validate import positive_float
from auvcas.core.names import DEFAULT_K_Z, DEFAULT_THETA_I

__all__ = ["Guidance", "theta_d_expr"]


@dataclass(frozen=True, kw_only=True)
class Guidance:
    """Theorem-1 guidance law (Eq. 15).

    Parameters
    ----------
    theta_I : float
        Maximum approach angle [rad], > 0.  Not printed in the paper; the default
        0.1 rad reproduces the paper's settling-time scale (~50 s) with its gains
        (docs/paper-reading.md).
    K_z : float
        Backstepping gain [1/m], > 0 (paper: 0.4).
    """

    theta_I: float = DEFAULT_THETA_I
    K_z: float = DEFAULT_K_Z

    def __post_init__(self) -> None:
        positive_float("theta_I", self.theta_I)
        positive_float("K_z", self.K_z)

    def theta_d(self, z: Any, z_ref: Any, w: Any, U: Any) -> Any:
        """Desired pitch theta_D [rad] (Eq. 15) at depth ``z`` [m], reference ``z_ref`` [m],
        heave velocity ``w`` [m/s] and surge speed ``U`` [m/s]."""
        return theta_d_expr(z, z_ref, w, U, self.theta_I, self.K_z)


def depth_term(z: Any, z_ref: Any, theta_I: Any, K_z: Any) -> Any:
    """``theta_I tanh(K_z (z - z_D))`` [rad]: the part of theta_D driven by depth error."""
    return theta_I * ca.tanh(K_z * (z - z_ref))


def flow_angle(w: Any, U: Any) -> Any:
    """``sigma_I = atan(w / U)`` [rad]: the angle-of-attack term of Eq. 15."""
    return ca.atan(w / U)


def theta_d_expr(z: Any, z_ref: Any, w: Any, U: Any, theta_I: Any, K_z: Any) -> Any:
    """Eq. 15 with every quantity possibly symbolic (CasADi SX/MX) or numeric.

    Parameters
    ----------
    z, z_ref : depth and reference depth [m, positive down].
    w : heave velocity [m/s].
    U : surge speed [m/s].
    theta_I : maximum approach angle [rad].
    K_z : backstepping gain [1/m].
    """
    return depth_term(z, z_ref, theta_I, K_z) + flow_angle(w, U)
