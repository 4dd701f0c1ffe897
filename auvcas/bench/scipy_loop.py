"""An independent closed loop in plain numpy, integrated by ``scipy.integrate.solve_ivp``.

The H-inf mission written out by hand from the equations -- the vehicle's heave and pitch
rows (:class:`~auvcas.model.vehicle.Vehicle`), the kinematics, Eq. 15 guidance, the Eq. 9-10 law
with its design plant evaluated at the current surge speed, ``D_i omega(t)`` and
``M Delta(t) N x`` (with the scenario's signal amplitude, phases and frequencies) -- with
no CasADi and no layouts.  It is the truth source of the simulation tests and the
reference of ``auvcas bench``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from auvcas.core.names import DEFAULT_DT, MISSION_DURATION
from auvcas.sim.scenarios import Scenario

__all__ = ["scipy_mission", "scipy_rhs"]


def scipy_rhs(
    sc: Scenario, K: np.ndarray
) -> tuple[Callable[..., np.ndarray], Callable[..., tuple[float, float]]]:
    """``rhs(t, x, z_ref)`` and ``law(t, x, z_ref) -> (delta, theta_d)`` of the H-inf loop.

    The design plant is the Jacobian at the origin of the controller's vehicle at the
    current ``U(t)``, written out: ``A = Minv [[Z_uw U, (Z_uq + m) U, 0], [M_uw U,
    (M_uq - m x_G) U, z_B B - z_G W]]``, ``B = Minv [Z_uuds, M_uuds] U^2``.
    """
    v, cv = sc.vehicle, sc.controller_vehicle
    profile = sc.profile
    th_I, K_z = sc.guidance.theta_I, sc.guidance.K_z
    lim = cv.stern_limit
    Di = sc.disturbance.Di if sc.disturbance is not None else np.zeros((3, 3))
    M = sc.uncertainty.M if sc.uncertainty is not None else np.zeros((3, 3))
    N = sc.uncertainty.N if sc.uncertainty is not None else np.zeros((3, 3))
    amp, phase = (
        (1.0, 0.0) if sc.disturbance is None else (sc.disturbance.amplitude, sc.disturbance.phase)
    )
    freqs, phases = (
        (np.ones(3), np.zeros(3))
        if sc.uncertainty is None
        else (np.asarray(sc.uncertainty.frequencies), np.asarray(sc.uncertainty.phases))
    )

    def rows(u: Any, w: float, q: float, th: float, delta: float, veh: Any) -> np.ndarray:
        m = veh.mass
        f_w = (
            (veh.weight - veh.buoyancy) * np.cos(th)
            + veh.Z_uw * u * w
            + (veh.Z_uq + m) * u * q
            + veh.Z_uuds * u**2 * delta
            + veh.Z_ww * w * abs(w)
            + veh.Z_qq * q * abs(q)
            + m * veh.z_G * q * q
        )
        f_q = (
            -(veh.z_G * veh.weight - veh.z_B * veh.buoyancy) * np.sin(th)
            - (veh.x_G * veh.weight - veh.x_B * veh.buoyancy) * np.cos(th)
            + veh.M_uw * u * w
            + (veh.M_uq - m * veh.x_G) * u * q
            + veh.M_uuds * u**2 * delta
            + veh.M_ww * w * abs(w)
            + veh.M_qq * q * abs(q)
            - m * veh.z_G * w * q
        )
        return np.linalg.solve(veh.mass_matrix, [f_w, f_q])

    def drift(u: float, x3: np.ndarray, veh: Any) -> np.ndarray:
        return np.append(rows(u, x3[0], x3[1], x3[2], 0.0, veh), x3[1])

    def design(u: float) -> tuple[np.ndarray, np.ndarray]:
        m = cv.mass
        top = np.linalg.solve(
            cv.mass_matrix,
            [
                [cv.Z_uw * u, (cv.Z_uq + m) * u, 0.0],
                [
                    cv.M_uw * u,
                    (cv.M_uq - m * cv.x_G) * u,
                    cv.z_B * cv.buoyancy - cv.z_G * cv.weight,
                ],
            ],
        )
        B = np.append(np.linalg.solve(cv.mass_matrix, [cv.Z_uuds, cv.M_uuds]) * u**2, 0.0)
        return np.vstack([top, [0.0, 1.0, 0.0]]), B

    def law(t: float, x: np.ndarray, z_ref: float) -> tuple[float, float]:
        w, q, th, z = x
        u = float(profile.at(t))
        theta_d = th_I * np.tanh(K_z * (z - z_ref)) + np.arctan(w / u)
        A, B = design(u)
        f = drift(u, x[:3], cv) - A @ x[:3]
        cmd = K @ np.array([w, q, th - theta_d]) - (B @ f) / (B @ B)
        return float(np.clip(cmd, -lim, lim)), float(theta_d)

    def rhs(t: float, x: np.ndarray, z_ref: float) -> np.ndarray:
        delta, _ = law(t, x, z_ref)
        w, q, th, _z = x
        u = float(profile.at(t))
        x3dot = np.append(rows(u, w, q, th, delta, v), q)
        # omega(t) = A sin(t + phi) (1, 1, 1); Delta(t) = diag(sin(f_i t + phi_i))
        omega = amp * np.sin(t + phase) * np.ones(3)
        Delta = np.sin(freqs * t + phases)
        x3dot = x3dot + Di @ omega + M @ (Delta * (N @ x[:3]))
        return np.append(x3dot, -u * np.sin(th) + w * np.cos(th))

    return rhs, law


def scipy_mission(
    sc: Scenario,
    K: Any,
    dt: float = DEFAULT_DT,
    duration: float = MISSION_DURATION,
    *,
    method: str = "RK45",
    rtol: float = 1e-6,
    atol: float = 1e-9,
) -> tuple[np.ndarray, np.ndarray]:
    """The H-inf closed loop with ``solve_ivp`` (default RK45, rtol 1e-6, atol 1e-9).

    One call per piece between depth-command breakpoints and speed knots, sampled every
    ``dt``.

    Returns
    -------
    t : numpy.ndarray, shape (N+1,)
        Sample times [s].
    x : numpy.ndarray, shape (N+1, 4)
        States ``(w, q, theta, z)``.
    """
    K = np.asarray(K, dtype=float).reshape(3)
    rhs, _ = scipy_rhs(sc, K)
    n = round(duration / dt)
    t = np.arange(n + 1) * dt
    inner = {b for b in sc.depth_steps.times if 0.0 < b < duration}
    inner |= {k for k, _ in sc.profile.knots if 0.0 < k < duration}
    edges = [0.0, *sorted(inner), duration]
    x = np.empty((t.size, 4))
    x[0] = sc.x0
    cur = np.asarray(sc.x0, dtype=float)
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        z_ref = float(sc.depth_steps.at(a + 1e-6 * dt))
        idx = np.flatnonzero((t > a + 1e-6 * dt) & (t <= b + 1e-6 * dt))
        sol = solve_ivp(
            rhs, (a, b), cur, method=method, t_eval=t[idx], args=(z_ref,), rtol=rtol, atol=atol
        )
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed on [{a:g}, {b:g}]: {sol.message}")
        x[idx] = sol.y.T
        cur = sol.y[:, -1] if sol.y.size else cur
    return t, x
