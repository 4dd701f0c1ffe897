"""The Prestero (2001) longitudinal equations in plain numpy: the tests' independent truth.

Written out from the thesis (ch. 3) and Fossen (2021, section 8) without any auvcas.model.dynamics
code, so that a mistake in the CasADi graph cannot hide in both.
"""

from __future__ import annotations

import math

import numpy as np

from auvcas.model.vehicle import Vehicle  # the parameter record only; no model code


def prestero_rhs(v: Vehicle, U: float, x: np.ndarray, delta: float) -> np.ndarray:
    """Longitudinal rigid-body + hydrodynamic equations (Prestero 2001 ch. 3; Fossen 2021).

    Rigid body with u' = 0, v = p = r = 0:
        heave: m (w' - u q - x_G q' - z_G q^2) = Z
        pitch: I_y q' + m (z_G w q - x_G (w' - u q)) = M
    with Z = Z_HS + Z_wdot w' + Z_qdot q' + Z_uw u w + Z_uq u q + Z_ww w|w| + Z_qq q|q|
    + Z_uuds u^2 delta, Z_HS = (W - B) cos(theta); and likewise M with
    M_HS = -(z_G W - z_B B) sin(theta) - (x_G W - x_B B) cos(theta).
    """
    w, q, theta, _ = x
    m = v.mass
    Mm = np.array(
        [
            [m - v.Z_wdot, -m * v.x_G - v.Z_qdot],
            [-m * v.x_G - v.M_wdot, v.inertia_y - v.M_qdot],
        ]
    )
    Z = (
        (v.weight - v.buoyancy) * math.cos(theta)
        + v.Z_uw * U * w
        + v.Z_uq * U * q
        + v.Z_ww * w * abs(w)
        + v.Z_qq * q * abs(q)
        + v.Z_uuds * U**2 * delta
        + m * U * q
        + m * v.z_G * q**2
    )
    M = (
        -(v.z_G * v.weight - v.z_B * v.buoyancy) * math.sin(theta)
        - (v.x_G * v.weight - v.x_B * v.buoyancy) * math.cos(theta)
        + v.M_uw * U * w
        + v.M_uq * U * q
        + v.M_ww * w * abs(w)
        + v.M_qq * q * abs(q)
        + v.M_uuds * U**2 * delta
        - m * v.z_G * w * q
        - m * v.x_G * U * q
    )
    wdot, qdot = np.linalg.solve(Mm, [Z, M])
    return np.array([wdot, qdot, q, -U * math.sin(theta) + w * math.cos(theta)])
