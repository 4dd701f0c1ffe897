"""Classical successive-loop depth autopilot: pitch PID inside, depth PI outside.

The comparison baseline a marine engineer would fly first (Fossen 2021, *Handbook of
Marine Craft Hydrodynamics and Motion Control*, 2nd ed., ch. 15, successive loop closure
of the depth autopilot): an inner PID on the pitch error with the measured pitch rate as
the derivative term, and an outer PI on the depth error giving a clamped pitch command.
:meth:`PIDAutopilot.tuned` places the poles of both loops on the linearised pitch and
depth dynamics of a vehicle; :class:`PIDAutopilot` is an
:class:`auvcas.control.base.Controller` whose two integrators are its states.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, replace
from typing import Literal

import casadi as ca
import numpy as np

from auvcas.control.base import ControlContext, controller_layout, saturate
from auvcas.core._validate import finite_float, positive_float
from auvcas.core.errors import AuvcasError
from auvcas.core.layout import Layout
from auvcas.model.dynamics import DivingPlaneModel
from auvcas.model.vehicle import Vehicle

__all__ = ["DEPTH_RATIOS", "PID_LAYOUT", "PIDAutopilot", "PIDDesign", "PIDDesignError", "pid_law"]

#: Inner-to-outer bandwidth ratios :meth:`PIDAutopilot.tuned` tries in turn when none is
#: given: the first whose whole linearised loop is Hurwitz is kept.  Successive-loop
#: closure assumes the depth loop much slower than the pitch loop; on the paper vehicle at
#: 2 m/s the textbook 5 leaves the coupled loop unstable (+0.036 +- 0.389j), 8 does not.
DEPTH_RATIOS: tuple[float, ...] = (5.0, 8.0, 12.0, 20.0)


class PIDDesignError(AuvcasError):
    """No successive-loop PID design with a Hurwitz running loop (the message says why)."""


#: Layout of :class:`PIDAutopilot`'s parameter vector (context, then gains and trims).
PID_LAYOUT = controller_layout(
    "pid",
    [
        ("Kp", 1),  # pitch proportional gain [rad/rad]
        ("Ki", 1),  # pitch integral gain [1/s]
        ("Kd", 1),  # pitch-rate gain [s]
        ("Kpz", 1),  # depth proportional gain [rad/m]
        ("Kiz", 1),  # depth integral gain [rad/(m s)]
        ("theta_max", 1),  # pitch-command clamp [rad]
        ("delta0", 1),  # stern angle at the design point (feed-forward) [rad]
        ("theta0", 1),  # pitch at the design point (feed-forward) [rad]
        ("aw", 1),  # back-calculation gain of the pitch integrator [s/(rad s)]
        ("aw_z", 1),  # back-calculation gain of the depth integrator [m s/(rad s)]
    ],
)


@dataclass(frozen=True)
class PIDDesign:
    """Evidence of a successive-loop pole placement (:meth:`PIDAutopilot.tuned`).

    Attributes
    ----------
    surge : float
        Design speed U [m/s].
    point : tuple of 3 floats
        Design operating point ``(w0, q0, theta0)`` (the level-flight trim by default).
    reduction : {"residualize", "neglect"}
        How the heave coupling was removed from the pitch model.
    a22, a23, b2 : float
        Reduced pitch model ``theta'' = a22 q + a23 theta + b2 delta`` [1/s, 1/s^2,
        1/s^2] (see :meth:`PIDAutopilot.tuned`).
    omega_n, zeta : float
        Inner-loop natural frequency [rad/s] and damping ratio.
    integral_pole : float
        Inner integral pole ``-omega_n / integral_ratio`` [1/s].
    omega_z, zeta_z : float
        Outer (depth) loop natural frequency [rad/s] and damping ratio.
    placed_inner, placed_outer : numpy.ndarray
        The poles asked for (inner 3, outer 2) [1/s].
    achieved_inner : numpy.ndarray
        Roots of the reduced pitch loop's characteristic polynomial with the gains.
    full_loop : numpy.ndarray
        Eigenvalues of the whole linearised loop ``(w, q, theta, xi_theta, z, xi_z)``
        (heave coupling and ``z' = -U sin(theta) + w cos(theta)`` included, clamp off):
        the running loop, which must be Hurwitz.
    depth_ratio : float or None
        The inner-to-outer bandwidth ratio used.
    tried : tuple of (float, float)
        ``(depth_ratio, max Re(full_loop))`` of every ratio tried [-, 1/s].
    """

    surge: float
    point: tuple[float, float, float]
    reduction: str
    a22: float
    a23: float
    b2: float
    omega_n: float
    zeta: float
    integral_pole: float
    omega_z: float
    zeta_z: float
    placed_inner: np.ndarray
    placed_outer: np.ndarray
    achieved_inner: np.ndarray
    full_loop: np.ndarray
    depth_ratio: float | None = None
    tried: tuple[tuple[float, float], ...] = ()

    @property
    def stable(self) -> bool:
        """True if the whole linearised loop is Hurwitz (every eigenvalue real part < 0)."""
        return bool(np.all(self.full_loop.real < 0))


@dataclass(frozen=True, kw_only=True)
class PIDAutopilot:
    """Successive-loop depth autopilot (Fossen 2021, ch. 15).

    Outer loop (depth PI, clamped)::

        e_z = z - z_ref,   xi_z' = e_z
        theta_ref = clamp(theta0 + Kpz e_z + Kiz xi_z, -theta_max, theta_max)

    Inner loop (pitch PID with the measured pitch rate as the D term)::

        e = theta - theta_ref,   xi' = e
        delta = sat(delta0 - Kp e - Kd q - Ki xi)

    ``z`` is positive down, so a positive depth error (too deep) asks for nose up.
    Anti-windup by back-calculation (Astrom & Hagglund): while an output is clamped, its
    integrator is driven so that the unclamped output tracks the clamped one with time
    constant ``T_t``::

        xi'   = e   - (sat(u) - u) / (Ki T_t)
        xi_z' = e_z + (theta_ref - theta_u) / (Kiz T_tz)

    (``u``, ``theta_u`` the unclamped outputs).  Unlike conditional integration this keeps
    the right-hand side continuous, so the adaptive CVODES backend does not chatter on the
    clamp.  The gains are fixed (tuned at one speed); the law reads ``U`` only through
    the plant.  Controller state ``xc = (xi [rad s], xi_z [m s])``.

    Parameters
    ----------
    Kp, Ki, Kd : float
        Pitch gains [rad/rad], [1/s], [s].  With ``b2 < 0`` (a positive stern angle
        pitches the nose down, as on REMUS) they are negative.
    Kpz, Kiz : float
        Depth gains [rad/m], [rad/(m s)], > 0 for a stable outer loop.
    theta_max : float
        Pitch-command clamp [rad], in (0, pi/2).
    delta0, theta0 : float
        Feed-forward stern angle and pitch [rad] (the design trim; 0 for none).
    tracking_time, tracking_time_z : float
        Anti-windup tracking times ``T_t``, ``T_tz`` [s], > 0 (:meth:`tuned`: ``1/omega_n``
        and ``1/omega_z``).
    design : PIDDesign or None
        How the gains were obtained (set by :meth:`tuned`).
    """

    Kp: float
    Ki: float
    Kd: float
    Kpz: float
    Kiz: float
    theta_max: float = 0.2
    delta0: float = 0.0
    theta0: float = 0.0
    tracking_time: float = 1.0
    tracking_time_z: float = 5.0
    design: PIDDesign | None = field(default=None, compare=False)
    name: str = field(default="pid", init=False)

    def __post_init__(self) -> None:
        for f in ("Kp", "Ki", "Kd", "Kpz", "Kiz", "delta0", "theta0"):
            object.__setattr__(self, f, finite_float(f, getattr(self, f)))
        tm = positive_float("theta_max", self.theta_max)
        if not tm < math.pi / 2:
            raise ValueError(f"theta_max must be < pi/2 rad, got {tm!r}")
        object.__setattr__(self, "theta_max", tm)
        for f in ("tracking_time", "tracking_time_z"):
            object.__setattr__(self, f, positive_float(f, getattr(self, f)))

    @classmethod
    def tuned(
        cls,
        vehicle: Vehicle,
        surge: float,
        *,
        omega_n: float = 1.0,
        zeta: float = 0.8,
        integral_ratio: float = 10.0,
        depth_ratio: float | None = None,
        zeta_z: float = 1.0,
        theta_max: float = 0.2,
        point: tuple[float, float, float] | None = None,
        reduction: Literal["residualize", "neglect"] = "residualize",
        require_stable: bool = True,
    ) -> PIDAutopilot:
        """Place the poles of both loops on the linearised dynamics at ``surge``.

        Inner loop: reduced pitch model ``theta'' = a22 q + a23 theta + b2 delta`` from
        the linearised plant ``A, B`` at the design point (:meth:`DivingPlaneModel.linearize`).
        ``reduction="neglect"`` drops the heave coupling ``A21 w`` (Fossen's reduced-order
        pitch model): ``a22 = A22, a23 = A23, b2 = B2``.  ``"residualize"`` (default)
        takes heave as quasi-steady, ``w = -(A12 q + A13 theta + B1 delta) / A11``, which
        keeps the destabilising Munk moment ``M_uw U w`` in the pitch model:
        ``a22 = A22 - A21 A12 / A11``, ``a23 = A23 - A21 A13 / A11``,
        ``b2 = B2 - A21 B1 / A11`` (1-based indices of the (w, q, theta) plant).  For REMUS
        100 at 1.5 m/s "neglect" leaves the coupled loop unstable; "residualize" does not
        (:attr:`PIDDesign.full_loop`).  The PID above gives the characteristic polynomial
        ``s^3 + (b2 Kd - a22) s^2 + (b2 Kp - a23) s + b2 Ki``.  Matching it with
        ``(s^2 + 2 zeta omega_n s + omega_n^2)(s + omega_n / r)``, ``r = integral_ratio``::

            Kd = (2 zeta omega_n + omega_n / r + a22) / b2
            Kp = (omega_n^2 (1 + 2 zeta / r) + a23) / b2
            Ki = omega_n^3 / (r b2)

        (Fossen's rule ``Ki ~ omega_n Kp / 10`` is the same integral pole, ``r = 10``,
        made exact here.)  Outer loop: with the inner loop closed (``theta ~ theta_ref``),
        ``z' = -U sin(theta) + w cos(theta) ~ -U theta`` near level flight, so the PI
        gives ``s^2 + U Kpz s + U Kiz``; with ``omega_z = omega_n / depth_ratio``::

            Kpz = 2 zeta_z omega_z / U,   Kiz = omega_z^2 / U

        The outer loop must be at least 5 times slower than the inner one
        (``depth_ratio >= 5``) for the successive-loop assumption to hold.

        Parameters
        ----------
        vehicle : Vehicle
        surge : float
            Design speed U [m/s].
        omega_n, zeta : float
            Inner-loop natural frequency [rad/s] and damping ratio (> 0).
        integral_ratio : float
            ``r`` > 1: integral pole at ``-omega_n / r``.
        depth_ratio : float, optional
            Inner-to-outer bandwidth ratio, >= 5.  None (default): the first of
            :data:`DEPTH_RATIOS` whose running loop is Hurwitz.
        zeta_z : float
            Outer-loop damping ratio (> 0).
        theta_max : float
            Pitch-command clamp [rad].
        point : tuple of 3 floats, optional
            Design point ``(w0, q0, theta0)``; default the level-flight trim
            (:func:`auvcas.model.trim.trim`), whose stern angle and pitch become the
            feed-forward ``delta0``, ``theta0``.
        require_stable : bool
            True (default): refuse a design whose running loop (:meth:`closed_loop_matrix`,
            every state of the loop that flies, linearised at the design point) is not
            Hurwitz.  False: return it, for inspection (``design.stable`` is False).

        Raises
        ------
        ValueError
            Bad arguments, ``depth_ratio < 5``, ``A11 = 0`` when residualising, or
            ``b2 = 0`` (no pitch authority).
        auvcas.model.trim.TrimError
            If ``point`` is None and the vehicle has no trim at ``surge``.
        PIDDesignError
            ``require_stable`` and no ratio tried gives a Hurwitz running loop (the message
            lists each ratio's largest real part).
        """
        ratios = DEPTH_RATIOS if depth_ratio is None else (depth_ratio,)
        tried: list[tuple[float, float]] = []
        for ratio in ratios:
            pid = cls._tuned_at(
                vehicle, surge, omega_n=omega_n, zeta=zeta, integral_ratio=integral_ratio,
                depth_ratio=ratio, zeta_z=zeta_z, theta_max=theta_max, point=point,
                reduction=reduction,
            )  # fmt: skip
            assert pid.design is not None
            tried.append((float(ratio), float(np.max(pid.design.full_loop.real))))
            if pid.design.stable:
                break
        object.__setattr__(
            pid, "design", replace(pid.design, depth_ratio=float(ratio), tried=tuple(tried))
        )
        if require_stable and not pid.design.stable:
            where = ", ".join(f"ratio {r:g}: {m:+.4g} 1/s" for r, m in tried)
            raise PIDDesignError(
                f"PID tuning for {vehicle.name} at U = {float(surge):g} m/s: the running loop "
                f"(w, q, theta, xi, z, xi_z) is not Hurwitz for any depth ratio tried "
                f"(max real part {where}; omega_n = {omega_n:g} rad/s, reduction {reduction})"
            )
        return pid

    @classmethod
    def _tuned_at(
        cls, vehicle: Vehicle, surge: float, *, omega_n: float, zeta: float,
        integral_ratio: float, depth_ratio: float, zeta_z: float, theta_max: float,
        point: tuple[float, float, float] | None, reduction: str,
    ) -> PIDAutopilot:  # fmt: skip
        """One pole placement (:meth:`tuned` with a given ``depth_ratio``, no check)."""
        U = positive_float("surge", surge)
        omega_n = positive_float("omega_n", omega_n)
        zeta = positive_float("zeta", zeta)
        zeta_z = positive_float("zeta_z", zeta_z)
        r = positive_float("integral_ratio", integral_ratio)
        if not r > 1:
            raise ValueError(f"integral_ratio must be > 1, got {integral_ratio!r}")
        ratio = positive_float("depth_ratio", depth_ratio)
        if ratio < 5:
            raise ValueError(
                f"depth_ratio must be >= 5 (outer loop at least 5x slower), got {depth_ratio!r}"
            )
        delta0 = 0.0
        if point is None:
            from auvcas.model.trim import trim

            tr = trim(vehicle, U)
            point, delta0 = tr.point, tr.delta
        plant = DivingPlaneModel(vehicle).linearize(surge=U, point=point)
        A, B = plant.A, plant.B.ravel()
        if reduction == "neglect":
            a22, a23, b2 = float(A[1, 1]), float(A[1, 2]), float(B[1])
        elif reduction == "residualize":
            if A[0, 0] == 0.0:
                raise ValueError("cannot residualise heave: A11 = 0 (no heave damping)")
            g = A[1, 0] / A[0, 0]
            a22 = float(A[1, 1] - g * A[0, 1])
            a23 = float(A[1, 2] - g * A[0, 2])
            b2 = float(B[1] - g * B[0])
        else:
            raise ValueError(f"reduction must be 'residualize' or 'neglect', got {reduction!r}")
        if b2 == 0.0:
            raise ValueError(f"no pitch authority at U = {U:g} m/s (b2 = 0)")
        p_i = omega_n / r
        Kd = (2 * zeta * omega_n + p_i + a22) / b2
        Kp = (omega_n**2 * (1 + 2 * zeta / r) + a23) / b2
        Ki = omega_n**3 / (r * b2)
        omega_z = omega_n / ratio
        Kpz = 2 * zeta_z * omega_z / U
        Kiz = omega_z**2 / U
        placed_inner = np.roots(np.polymul([1, 2 * zeta * omega_n, omega_n**2], [1, p_i]))
        placed_outer = np.roots([1, 2 * zeta_z * omega_z, omega_z**2])
        achieved = np.roots([1, b2 * Kd - a22, b2 * Kp - a23, b2 * Ki])
        pid = cls(
            Kp=Kp, Ki=Ki, Kd=Kd, Kpz=Kpz, Kiz=Kiz, theta_max=theta_max, delta0=delta0,
            theta0=float(point[2]), tracking_time=1 / omega_n, tracking_time_z=1 / omega_z,
        )  # fmt: skip
        full = np.linalg.eigvals(pid.closed_loop_matrix(plant))
        design = PIDDesign(
            surge=U,
            point=tuple(float(v) for v in point),
            reduction=reduction,
            a22=a22,
            a23=a23,
            b2=b2,
            omega_n=omega_n,
            zeta=zeta,
            integral_pole=-p_i,
            omega_z=omega_z,
            zeta_z=zeta_z,
            placed_inner=_sorted(placed_inner),
            placed_outer=_sorted(placed_outer),
            achieved_inner=_sorted(achieved),
            full_loop=_sorted(full),
        )
        object.__setattr__(pid, "design", design)
        return pid

    def closed_loop_matrix(self, plant) -> np.ndarray:
        """State matrix of the linearised loop ``(w, q, theta, xi, z, xi_z)`` (clamp off).

        Uses the plant's ``A``, ``B`` and the depth row linearised at its point,
        ``z' ~ cos(theta0) w - (U cos(theta0) + w0 sin(theta0)) theta``.
        """
        A, B = np.asarray(plant.A), np.asarray(plant.B).ravel()
        w0, _, th0 = plant.point
        U = plant.surge
        # delta - delta0 = -Kp (theta - theta_ref) - Kd q - Ki xi,
        # theta_ref - theta0 = Kpz z + Kiz xi_z   (deviations; z_ref = 0)
        # state s = (w, q, theta, xi, z, xi_z)
        K = np.array([0.0, -self.Kd, -self.Kp, -self.Ki, self.Kp * self.Kpz, self.Kp * self.Kiz])
        M = np.zeros((6, 6))
        M[:3, :3] = A
        M[:3, :] += np.outer(B, K)
        M[3, :] = [0, 0, 1, 0, -self.Kpz, -self.Kiz]  # xi' = theta - theta_ref
        M[4, :] = [math.cos(th0), 0, -(U * math.cos(th0) + w0 * math.sin(th0)), 0, 0, 0]
        M[5, 4] = 1.0  # xi_z' = z - z_ref
        return M

    def n_states(self) -> int:
        """Two integrators: pitch error and depth error."""
        return 2

    def initial_state(self, x0: np.ndarray, ctx: ControlContext) -> np.ndarray:
        """Integrators start at zero."""
        return np.zeros(2)

    def layout(self) -> Layout:
        """:data:`PID_LAYOUT`."""
        return PID_LAYOUT

    def parameters(self, ctx: ControlContext) -> np.ndarray:
        """``p`` packed by :data:`PID_LAYOUT`."""
        return PID_LAYOUT.pack(
            ctx=ctx.context(), Kp=self.Kp, Ki=self.Ki, Kd=self.Kd, Kpz=self.Kpz,
            Kiz=self.Kiz, theta_max=self.theta_max, delta0=self.delta0, theta0=self.theta0,
            aw=_aw(self.Ki, self.tracking_time), aw_z=_aw(self.Kiz, self.tracking_time_z),
        )  # fmt: skip

    def law(self) -> ca.Function:
        """``law(t, x, xc[2], z_ref, U, p) -> (delta, xc_dot[2], theta_ref)``."""
        return pid_law()


@functools.cache
def pid_law() -> ca.Function:
    """The successive-loop law of :class:`PIDAutopilot` (built once, no numbers inside)."""
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", 4)
    xc = ca.SX.sym("xc", 2)
    z_ref = ca.SX.sym("z_ref")
    U = ca.SX.sym("U")
    p = ca.SX.sym("p", PID_LAYOUT.size)
    c = PID_LAYOUT.unpack(p)
    q, theta, z = x[1], x[2], x[3]
    xi, xi_z = xc[0], xc[1]
    e_z = z - z_ref
    theta_u = c.theta0 + c.Kpz * e_z + c.Kiz * xi_z
    theta_ref = ca.fmin(ca.fmax(theta_u, -c.theta_max), c.theta_max)
    e = theta - theta_ref
    u = c.delta0 - c.Kp * e - c.Kd * q - c.Ki * xi
    limit = c.ctx.stern_limit
    delta = saturate(u, limit)
    # back-calculation anti-windup (continuous): zero while nothing is clamped
    xi_dot = e - c.aw * (delta - u)
    xi_z_dot = e_z + c.aw_z * (theta_ref - theta_u)
    return ca.Function(
        "pid_successive_loop",
        [t, x, xc, z_ref, U, p],
        [delta, ca.vertcat(xi_dot, xi_z_dot), theta_ref],
        ["t", "x", "xc", "z_ref", "U", "p"],
        ["delta", "xc_dot", "theta_d"],
    )


def _aw(Ki: float, T_t: float) -> float:
    """Back-calculation gain ``1 / (Ki T_t)`` (0 without integral action)."""
    return 0.0 if Ki == 0.0 else 1.0 / (Ki * T_t)


def _sorted(z: np.ndarray) -> np.ndarray:
    out = np.array(sorted(np.asarray(z, dtype=complex), key=lambda v: (v.real, v.imag)))
    out.setflags(write=False)
    return out
