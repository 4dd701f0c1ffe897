"""The interface every closed-loop controller implements (H-infinity, FOFTSMC, ...).

A controller is a description, not a running object: it returns a CasADi Function that
the simulation backends (CVODES, RK4, generated C) compose with the plant.  Controller
states (e.g. fractional-order filter states) are integrated together with the plant.

So that one compiled C library serves every vehicle, gain, surge speed and guidance
setting, the numbers of a run enter the law through a parameter vector ``p`` rather than
as constants: the Function graph depends only on the controller's *type* and structural
options (e.g. a filter order).  ``p`` is a :class:`~auvcas.core.layout.Layout` that starts with
the context block :data:`CONTEXT_LAYOUT` (guidance, stern limit, the controller's model of
the vehicle and its design point) and continues with the controller's own numbers.  The
measured surge speed ``U`` is a separate input of the law, evaluated at every instant.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import casadi as ca
import numpy as np

from auvcas.control.guidance import Guidance, theta_d_expr
from auvcas.core._memo import Memo
from auvcas.core.layout import Layout, Unpacked
from auvcas.model.dynamics import DivingPlaneModel, features, model_family
from auvcas.model.vehicle import FEATURES, VEHICLE_LAYOUT

__all__ = [
    "CONTEXT_LAYOUT",
    "ControlContext",
    "Controller",
    "context_symbols",
    "controller_layout",
    "LawSymbols",
    "hinf_command",
    "law_function",
    "law_symbols",
    "saturate",
]


@dataclass(frozen=True)
class ControlContext:
    """What a controller may know about the run it is placed in.

    Attributes
    ----------
    model : DivingPlaneModel
        The controller's model of the vehicle (its design vehicle; the simulated plant may
        differ, e.g. in a Monte Carlo campaign).
    surge : float
        Surge speed at the start of the run [m/s] (initial controller states); the law
        itself reads the measured ``U(t)``.
    guidance : Guidance
        Theorem-1 guidance (theta_I, K_z).
    stern_limit : float
        Stern-plane saturation [rad].
    point : tuple of 3 floats
        Design operating point ``(w0 [m/s], q0 [rad/s], theta0 [rad])`` of the design
        plant (default the origin, the paper's choice).
    trim_delta : float or None
        Stern angle of a trim at ``point`` [rad]: the H-inf law then regulates about the
        trim (:func:`hinf_command`).  None (default): about the origin, as the paper.
    """

    model: DivingPlaneModel
    surge: float
    guidance: Guidance
    stern_limit: float
    point: tuple[float, float, float] = (0.0, 0.0, 0.0)
    trim_delta: float | None = None

    def context(self) -> dict[str, Any]:
        """Values of the :data:`CONTEXT_LAYOUT` fields."""
        cf, g0, g1t = _CANCELLATION.get(
            (self.model.vehicle, tuple(self.point)), lambda: _cancellation(self.model, self.point)
        )
        return {
            "theta_I": self.guidance.theta_I,
            "K_z": self.guidance.K_z,
            "stern_limit": self.stern_limit,
            "vehicle": self.model.coefficients,
            "cf": cf,
            "g0": g0,
            "g1_theta": g1t,
            **_trim_offsets(self),
        }


def _trim_offsets(ctx: ControlContext) -> dict[str, Any]:
    """``e0`` and ``c_off`` of :func:`hinf_command`: zero without a trim.

    About a trim ``(x0, delta0)`` the law is ``delta0 + K (e - e0) - B+ (f(x) - f(x0))``,
    i.e. ``K (e - e0) - B+ f(x) + c_off`` with ``e0 = (w0, q0, 0)`` (at depth, theta_D =
    atan(w0 / U) = theta0 in level trim) and ``c_off = delta0 + B+ f(x0)``, evaluated at
    the design speed ``ctx.surge``.
    """
    if ctx.trim_delta is None:
        return {"e0": np.zeros(3), "c_off": 0.0}
    x0 = np.asarray(ctx.point, dtype=float)
    plant = ctx.model.linearize(surge=ctx.surge, point=x0)
    F = np.asarray(ctx.model.drift(x0, ctx.surge), dtype=float).ravel()
    c0 = float((np.linalg.pinv(plant.B) @ (F[:3] - plant.A @ x0)).item())
    return {"e0": np.array([x0[0], x0[1], 0.0]), "c_off": float(ctx.trim_delta) + c0}


_CANCELLATION: Memo[tuple[np.ndarray, np.ndarray, np.ndarray]] = Memo(
    "cancellation coefficients", maxsize=256
)


def _cancellation(model: DivingPlaneModel, point: Any) -> tuple[np.ndarray, ...]:
    """``(cf, g0, g1_theta)`` of :func:`context_symbols` for ``model`` at ``point``.

    ``B(U)+ f(x) = (Bp2 (A_x phi) - (g0 + U g1) . x3) / U^2``; the ``U w`` and ``U q``
    columns of ``g1 = Bp2 A1`` are features too (``phi[2:4]``), so they are folded into
    ``cf = Bp2 A_x - (0, 0, g1_w, g1_q, 0, ...)``, leaving ``g1_theta`` (zero at the
    origin, where the theta column of A does not depend on U).
    """
    A0, A1, Bp2 = design_plant_coefficients(model, point)
    g1 = Bp2 @ A1
    cf = Bp2 @ VEHICLE_LAYOUT.unpack(model.coefficients).A_x
    i_w, i_q = FEATURES.index("Uw"), FEATURES.index("Uq")
    cf[i_w] -= g1[0]
    cf[i_q] -= g1[1]
    return cf, Bp2 @ A0, np.array([g1[2]])


def design_plant_coefficients(
    model: DivingPlaneModel, point: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The design plant of ``model`` at ``point`` as exact functions of the surge speed.

    The (w, q) rows of the Jacobian (Eq. 12) are affine in U for every vehicle of the
    family -- ``A(U) = A0 + U A1`` -- and the input column is ``B(U) = U^2 B2`` with
    ``B2[2] = 0``, so the pseudo-inverse (Remark 5) is ``B(U)+ = Bp2 / U^2`` with
    ``Bp2 = B2^T / (B2^T B2)``.  The law evaluates those at the measured U, which costs a
    few multiplications instead of a symbolic Jacobian.

    Returns
    -------
    A0, A1 : numpy.ndarray, shape (2, 3)
        U-independent and U-proportional parts of the top two rows of A [1/s, 1/m].
    Bp2 : numpy.ndarray, shape (2,)
        Top two entries of ``B2^T / (B2^T B2)``.
    """
    J0, _ = model.jacobians(point, 0.0, 0.0)
    J1, B1 = model.jacobians(point, 0.0, 1.0)
    A0 = np.asarray(J0, dtype=float)[:2]
    A1 = np.asarray(J1, dtype=float)[:2] - A0
    B2 = np.asarray(B1, dtype=float).ravel()
    return A0, A1, B2[:2] / float(B2 @ B2)


#: Context block at the start of every controller parameter vector.
CONTEXT_LAYOUT = Layout(
    "context",
    [
        ("theta_I", 1),  # maximum approach angle [rad]
        ("K_z", 1),  # guidance gain [1/m]
        ("stern_limit", 1),  # [rad]
        ("vehicle", VEHICLE_LAYOUT),  # the controller's model of the vehicle
        # cancellation B(U)+ f(x) = (cf . phi(x, U) - g0 . x3 - U g1_theta theta) / U^2
        # (see context_symbols)
        ("cf", len(FEATURES)),
        ("g0", 3),
        ("g1_theta", 1),
        # regulation about a trim (zero: about the origin, the paper's law)
        ("e0", 3),
        ("c_off", 1),
    ],
)


def controller_layout(name: str, own: list[tuple[str, Any]]) -> Layout:
    """Layout of a controller's ``p``: :data:`CONTEXT_LAYOUT` then its own fields."""
    return Layout(name, [("ctx", CONTEXT_LAYOUT), *own])


def context_symbols(ctx_sym: Unpacked, U: Any) -> Unpacked:
    """The unpacked context plus its design plant at the current speed ``U`` (symbolic).

    Adds ``cancellation(x)``, the term ``B(U)+ f(x)`` of Eq. 9 with ``f = F - A x`` for the
    controller's model at the measured speed.  With :func:`design_plant_coefficients`
    (``A(U) = A0 + U A1`` on the (w, q) rows, ``B(U)+ = Bp2 / U^2``; the theta row of ``f``
    is ``q - q = 0``) and ``(w', q') = A_x phi(x, U)`` at ``delta = 0``
    (:func:`auvcas.model.dynamics.features`) it is ``(cf . phi - g0 . x3 - U g1_theta theta) / U^2``
    with the packed ``cf`` (``Bp2 A_x`` with the ``U w``, ``U q`` columns of ``Bp2 A1``
    folded in), ``g0 = Bp2 A0`` and ``g1_theta``: a dot product with the plant's own
    features instead of a Jacobian and a matrix inverse.  Also the model's drift
    ``F(x3, U)`` (a function of ``x3``) and input column ``G(U)``.
    """
    fam = model_family()
    v = ctx_sym.vehicle.vector
    out = Unpacked(ctx_sym)
    out.vector = ctx_sym.vector

    def cancellation(x: Any) -> Any:
        phi = features(x, U)
        lin = ca.dot(ctx_sym.g0, x[:3]) + U * ctx_sym.g1_theta * x[2]
        return (ca.dot(ctx_sym.cf, phi) - lin) / (U * U)

    out["cancellation"] = cancellation
    out["drift"] = lambda x3: fam.drift(x3, U, v)
    out["G"] = fam.input_matrix(U, v)
    return out


def saturate(u: Any, limit: Any) -> Any:
    """``sat(u)`` to ``[-limit, limit]``; NaN when ``u`` is not finite (symbolic).

    ``fmin(fmax(NaN, -l), l)`` would return a limit and hide a broken loop: a non-finite
    command is kept non-finite so that the run is reported as diverged.
    """
    sat = ca.fmin(ca.fmax(u, -limit), limit)
    return ca.if_else(ca.fabs(u) < ca.inf, sat, float("nan"))


@dataclass(frozen=True)
class LawSymbols:
    """The inputs of a law Function (:meth:`Controller.law`), symbolic."""

    t: Any
    x: Any
    xc: Any
    z_ref: Any
    U: Any
    p: Any


def law_symbols(n_p: int, n_c: int = 0) -> LawSymbols:
    """Fresh SX inputs ``t, x[4], xc[n_c], z_ref, U, p[n_p]`` of a law."""
    return LawSymbols(
        t=ca.SX.sym("t"), x=ca.SX.sym("x", 4), xc=ca.SX.sym("xc", n_c, 1),
        z_ref=ca.SX.sym("z_ref"), U=ca.SX.sym("U"), p=ca.SX.sym("p", n_p),
    )  # fmt: skip


def law_function(name: str, s: LawSymbols, delta: Any, xc_dot: Any, theta_d: Any) -> ca.Function:
    """The law Function with the protocol's input and output names."""
    return ca.Function(
        name,
        [s.t, s.x, s.xc, s.z_ref, s.U, s.p],
        [delta, xc_dot, theta_d],
        ["t", "x", "xc", "z_ref", "U", "p"],
        ["delta", "xc_dot", "theta_d"],
    )


def hinf_command(x: Any, z_ref: Any, U: Any, cs: Unpacked, K: Any) -> tuple[Any, Any]:
    """The H-inf law of Eqs. 9-10 with guidance (Eq. 15), symbolic: ``(delta, theta_D)``.

    ``delta = sat(K e - B+ f(x))``, ``e = (w, q, theta - theta_D)``,
    ``theta_D = theta_I tanh(K_z (z - z_ref)) + atan(w / U)``, with ``cs`` from
    :func:`context_symbols` and ``K`` a 1x3 gain (fixed, or K(U) of a schedule).
    """
    w, q, theta, z = x[0], x[1], x[2], x[3]
    theta_d = theta_d_expr(z, z_ref, w, U, cs.theta_I, cs.K_z)
    e = ca.vertcat(w, q, theta - theta_d)
    # B+ f(x), f = F - A x at the measured U; e0, c_off: about a trim (0 about the origin)
    u = ca.mtimes(K, e - cs.e0) - cs.cancellation(x) + cs.c_off
    return saturate(u, cs.stern_limit), theta_d


@runtime_checkable
class Controller(Protocol):
    """Protocol of a closed-loop depth controller.

    Attributes
    ----------
    name : str
        Short identifier (``"hinf"``, ``"foftsmc"``).
    """

    name: str

    def n_states(self) -> int:
        """Number of internal controller states integrated with the plant (0 if none)."""
        ...

    def initial_state(self, x0: np.ndarray, ctx: ControlContext) -> np.ndarray:
        """Initial controller state, shape ``(n_states,)``, given plant state ``x0`` (4,)."""
        ...

    def layout(self) -> Layout:
        """Layout of the parameter vector ``p`` (see :func:`controller_layout`)."""
        ...

    def parameters(self, ctx: ControlContext) -> np.ndarray:
        """Numeric parameter vector ``p`` packed by :meth:`layout`."""
        ...

    def law(self) -> ca.Function:
        """The control law as a CasADi Function.

        Signature ``law(t, x[4], xc[n], z_ref, U, p) -> (delta, xc_dot[n], theta_d)``
        with ``delta`` the *saturated* stern angle [rad] (NaN if the unsaturated command is
        not finite, so that a broken loop is reported, not clipped), ``xc_dot`` the
        controller-state derivative and ``theta_d`` the desired pitch [rad].  ``U`` is the
        measured surge speed [m/s] at ``t``.  Numbers of the run come from ``p``, never
        baked in, so that the graph -- and the generated C -- depends only on the
        controller type.  No callbacks or external calls: it must be code-generatable.
        """
        ...
