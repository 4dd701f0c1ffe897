"""LQR/LQI depth controller: optimal state feedback with a depth-error integral.

The baseline an AUV engineer computes first: ``control.lqr`` (python-control) on the same
linearisation the other laws use, augmented with the depth and the integral of the depth
error.  About the design point ``(x0, delta0)`` (the level-flight trim by default) the
deviation state is ``s = (w - w0, q, theta - theta0, e_z, xi)`` with ``e_z = z - z_ref``
and ``xi' = e_z``; its linear model is

    s' = A_a s + B_a (delta - delta0),
    A_a = [[A, 0, 0], [c_w, 0, c_theta, 0, 0], [0, 0, 0, 1, 0]],  B_a = [B; 0; 0],

with the depth row ``z' ~ cos(theta0) w - (U cos(theta0) + w0 sin(theta0)) theta`` (the
linearised ``z' = -U sin(theta) + w cos(theta)``).  ``K = control.lqr(A_a, B_a, Q, R)``
minimises ``int s' Q s + R (delta - delta0)^2 dt`` and the law is

    u = delta0 - K s,   delta = sat(u),
    xi' = e_z - (delta - u) / (K_xi T_t)          (back-calculation anti-windup),

the trim ``delta0`` being the feed-forward.  The depth error fed to the law is clamped to
``+-depth_error_limit`` so that a large step asks for a bounded pitch, as a guidance law
would.  Default weights by Bryson's rule (``1 / max^2`` of each state and of the stern
angle, :class:`LQRDesign` records them).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from auvcas.control.base import ControlContext, controller_layout, saturate
from auvcas.core._validate import finite_float, positive_float
from auvcas.core.layout import Layout
from auvcas.model.dynamics import DivingPlaneModel
from auvcas.model.vehicle import Vehicle

__all__ = ["BRYSON_MAX", "LQR_LAYOUT", "LQRDesign", "LQRDepth", "augmented_plant", "lqr_law"]

#: Layout of :class:`LQRDepth`'s parameter vector (context, then gains and trim).
LQR_LAYOUT = controller_layout(
    "lqr",
    [
        ("K", 5),  # gain on (w - w0, q, theta - theta0, e_z, xi) [rad per unit]
        ("x0", 3),  # design point (w0 [m/s], q0 [rad/s], theta0 [rad])
        ("delta0", 1),  # feed-forward stern angle [rad]
        ("e_max", 1),  # depth-error clamp [m]
        ("aw", 1),  # back-calculation gain 1 / (K_xi T_t) [m s / (rad s)]
    ],
)

#: Bryson's-rule maxima of ``(w [m/s], q [rad/s], theta [rad], e_z [m], xi [m s])``:
#: ``Q = diag(1 / max^2)``; ``R = 1 / stern_limit^2``.
BRYSON_MAX: tuple[float, float, float, float, float] = (0.2, 0.1, 0.2, 1.0, 10.0)


@dataclass(frozen=True)
class LQRDesign:
    """Evidence of an LQI design (:meth:`LQRDepth.tuned`).

    Attributes
    ----------
    surge : float
        Design speed U [m/s].
    point : tuple of 3 floats
        Design point ``(w0, q0, theta0)``; ``delta0`` the trim stern angle [rad].
    delta0 : float
    A_a, B_a : numpy.ndarray
        Augmented plant, shapes (5, 5) and (5, 1).
    Q, R : numpy.ndarray
        Weights, shapes (5, 5) and (1, 1).
    K : numpy.ndarray
        Gain of ``u = delta0 - K s``, shape (1, 5).
    riccati : numpy.ndarray
        Solution ``P`` of the algebraic Riccati equation (from ``control.lqr``).
    closed_loop : numpy.ndarray
        Eigenvalues of ``A_a - B_a K`` (the running loop, unsaturated) [1/s].
    """

    surge: float
    point: tuple[float, float, float]
    delta0: float
    A_a: np.ndarray
    B_a: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    K: np.ndarray
    riccati: np.ndarray
    closed_loop: np.ndarray

    @property
    def stable(self) -> bool:
        """True if ``A_a - B_a K`` is Hurwitz."""
        return bool(np.all(self.closed_loop.real < 0))


def augmented_plant(plant) -> tuple[np.ndarray, np.ndarray]:
    """``(A_a, B_a)`` of the module docstring from a :class:`LinearPlant` at its point."""
    A, B = np.asarray(plant.A, dtype=float), np.asarray(plant.B, dtype=float).reshape(3, 1)
    w0, _, th0 = plant.point
    U = plant.surge
    A_a = np.zeros((5, 5))
    A_a[:3, :3] = A
    A_a[3, 0] = math.cos(th0)
    A_a[3, 2] = -(U * math.cos(th0) + w0 * math.sin(th0))
    A_a[4, 3] = 1.0
    B_a = np.zeros((5, 1))
    B_a[:3] = B
    return A_a, B_a


@dataclass(frozen=True, kw_only=True)
class LQRDepth:
    """LQI depth controller (module docstring): ``delta = sat(delta0 - K s)``.

    Parameters
    ----------
    K : sequence of 5 floats
        Gain on ``(w - w0, q, theta - theta0, e_z, xi)``; ``K[4]`` (the integral gain)
        must not be 0.
    point : tuple of 3 floats
        Design point ``(w0, q0, theta0)``.
    delta0 : float
        Feed-forward stern angle [rad].
    depth_error_limit : float
        Clamp of ``e_z`` [m], > 0.
    tracking_time : float
        Anti-windup time constant ``T_t`` [s], > 0.
    design : LQRDesign or None
        How the gain was obtained (set by :meth:`tuned`).
    """

    K: tuple[float, ...]
    point: tuple[float, float, float] = (0.0, 0.0, 0.0)
    delta0: float = 0.0
    depth_error_limit: float = 2.0
    tracking_time: float = 2.0
    design: LQRDesign | None = field(default=None, compare=False)
    name: str = field(default="lqr", init=False)

    def __post_init__(self) -> None:
        K = np.asarray(self.K, dtype=float).ravel()
        if K.shape != (5,) or not np.all(np.isfinite(K)):
            raise ValueError(f"LQRDepth.K must be 5 finite numbers, got {self.K!r}")
        if K[4] == 0.0:
            raise ValueError("LQRDepth.K[4] (the integral gain) must not be 0")
        object.__setattr__(self, "K", tuple(float(v) for v in K))
        pt = np.asarray(self.point, dtype=float).ravel()
        if pt.shape != (3,) or not np.all(np.isfinite(pt)):
            raise ValueError(f"LQRDepth.point must be 3 finite numbers, got {self.point!r}")
        object.__setattr__(self, "point", tuple(float(v) for v in pt))
        object.__setattr__(self, "delta0", finite_float("delta0", self.delta0))
        for f in ("depth_error_limit", "tracking_time"):
            object.__setattr__(self, f, positive_float(f, getattr(self, f)))

    @classmethod
    def tuned(
        cls,
        vehicle: Vehicle,
        surge: float,
        *,
        maxima: tuple[float, float, float, float, float] = BRYSON_MAX,
        point: tuple[float, float, float] | None = None,
        depth_error_limit: float = 2.0,
        tracking_time: float = 2.0,
    ) -> LQRDepth:
        """LQI gain by ``control.lqr`` on the augmented plant at ``surge``.

        Parameters
        ----------
        vehicle : Vehicle
        surge : float
            Design speed U [m/s].
        maxima : 5 floats
            Bryson's-rule maxima (:data:`BRYSON_MAX`), each > 0; ``R = 1/stern_limit^2``.
        point : tuple of 3 floats, optional
            Design point; default the level-flight trim (:func:`auvcas.model.trim.trim`),
            whose stern angle becomes the feed-forward ``delta0``.  An explicit point has
            ``delta0 = 0``.
        depth_error_limit, tracking_time : float
            See the class.

        Raises
        ------
        ValueError
            Bad arguments, or a closed loop that is not Hurwitz (an unstabilisable plant).
        auvcas.model.trim.TrimError
            If ``point`` is None and the vehicle has no trim at ``surge``.
        """
        import control

        U = positive_float("surge", surge)
        mx = np.asarray(maxima, dtype=float).ravel()
        if mx.shape != (5,) or not np.all(np.isfinite(mx) & (mx > 0)):
            raise ValueError(f"maxima must be 5 finite numbers > 0, got {maxima!r}")
        delta0 = 0.0
        if point is None:
            from auvcas.model.trim import trim

            tr = trim(vehicle, U)
            point, delta0 = tr.point, tr.delta
        plant = DivingPlaneModel(vehicle).linearize(surge=U, point=point)
        A_a, B_a = augmented_plant(plant)
        Q = np.diag(1.0 / mx**2)
        R = np.array([[1.0 / vehicle.stern_limit**2]])
        K, P, eig = control.lqr(A_a, B_a, Q, R)
        K = np.asarray(K, dtype=float).reshape(1, 5)
        closed = np.linalg.eigvals(A_a - B_a @ K)
        design = LQRDesign(
            surge=U, point=tuple(float(v) for v in point), delta0=float(delta0), A_a=A_a,
            B_a=B_a, Q=Q, R=R, K=K, riccati=np.asarray(P, dtype=float),
            closed_loop=np.array(sorted(closed, key=lambda z: (z.real, z.imag))),
        )  # fmt: skip
        if not design.stable:
            raise ValueError(f"LQR loop at U = {U:g} m/s is not Hurwitz: {closed}")
        ctl = cls(
            K=tuple(K.ravel()), point=design.point, delta0=design.delta0,
            depth_error_limit=depth_error_limit, tracking_time=tracking_time,
        )  # fmt: skip
        object.__setattr__(ctl, "design", design)
        return ctl

    def n_states(self) -> int:
        """One integrator: the depth error."""
        return 1

    def initial_state(self, x0: np.ndarray, ctx: ControlContext) -> np.ndarray:
        """The integrator starts at zero."""
        return np.zeros(1)

    def layout(self) -> Layout:
        """:data:`LQR_LAYOUT`."""
        return LQR_LAYOUT

    def parameters(self, ctx: ControlContext) -> np.ndarray:
        """``p`` packed by :data:`LQR_LAYOUT`."""
        return LQR_LAYOUT.pack(
            ctx=ctx.context(), K=np.asarray(self.K), x0=np.asarray(self.point),
            delta0=self.delta0, e_max=self.depth_error_limit,
            aw=1.0 / (self.K[4] * self.tracking_time),
        )  # fmt: skip

    def law(self) -> ca.Function:
        """``law(t, x, xc[1], z_ref, U, p) -> (delta, xc_dot[1], theta_ref)``."""
        return lqr_law()


@functools.cache
def lqr_law() -> ca.Function:
    """The LQI law of :class:`LQRDepth` (built once, no numbers inside)."""
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", 4)
    xc = ca.SX.sym("xc", 1)
    z_ref = ca.SX.sym("z_ref")
    U = ca.SX.sym("U")
    p = ca.SX.sym("p", LQR_LAYOUT.size)
    c = LQR_LAYOUT.unpack(p)
    e_z = ca.fmin(ca.fmax(x[3] - z_ref, -c.e_max), c.e_max)
    s = ca.vertcat(x[0] - c.x0[0], x[1] - c.x0[1], x[2] - c.x0[2], e_z, xc[0])
    u = c.delta0 - ca.dot(c.K, s)
    delta = saturate(u, c.ctx.stern_limit)
    xi_dot = e_z - c.aw * (delta - u)
    return ca.Function(
        "lqr_depth",
        [t, x, xc, z_ref, U, p],
        [delta, xi_dot, c.x0[2]],
        ["t", "x", "xc", "z_ref", "U", "p"],
        ["delta", "xc_dot", "theta_d"],
    )
