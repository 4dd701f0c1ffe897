"""The H-infinity state-feedback depth controller (paper Eqs. 9-10) and the controller registry.

:class:`HinfController` is the paper's inner loop ``delta = sat(K e - B+ f(x))`` with
``e = (w, q, theta - theta_D)``, ``theta_D`` from the Theorem-1 guidance and
``f(x) = F(x) - A x`` the drift that the design matrix A does not capture.  It implements
:class:`auvcas.control_base.Controller`: its CasADi law takes every number of the run
(surge, guidance, stern limit, design plant, gain) from the parameter vector ``p``, so one
compiled C library serves every gain and speed.  :func:`make_controller` builds a
controller by name ("hinf", "foftsmc").
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from auvcas._validate import finite_vector
from auvcas.control_base import (
    N_CONTEXT_PARAMS,
    ControlContext,
    Controller,
    context_parameters,
    context_symbols,
)
from auvcas.guidance import theta_d_expr

if TYPE_CHECKING:
    from auvcas.scenarios import Scenario

__all__ = ["CONTROLLER_NAMES", "HinfController", "make_controller"]

#: Names accepted by :func:`make_controller`.
CONTROLLER_NAMES: tuple[str, ...] = ("hinf", "foftsmc")


@dataclass(frozen=True)
class HinfController:
    """LMI H-infinity state feedback with nonlinearity cancellation (paper Eqs. 9-10).

    ``delta = sat(K e - B+ f(x))``, ``e = (w, q, theta - theta_D)``,
    ``theta_D = theta_I tanh(K_z (z - z_D)) + atan(w / U)`` (Eq. 15),
    ``f(x) = F(x) - A x`` with ``F`` the model's (w, q, theta) drift and ``A`` the design
    matrix, ``B+`` the pseudo-inverse of the design ``B`` (Remark 5), ``sat`` the stern
    limit.  The gain multiplies the error ``e``, not ``x``: since ``theta_D`` contains
    ``atan(w/U) ~ w/U``, the loop closed near the origin is ``A + B K T`` with
    ``e = T x`` (see :func:`auvcas.lmi.guidance_transform`); :func:`auvcas.lmi.design`
    certifies exactly that loop.

    Parameters
    ----------
    K : sequence of 3 floats
        Gain ``(k_w [rad s/m], k_q [rad s/rad], k_theta [rad/rad])``.
    """

    K: np.ndarray
    name: str = field(default="hinf", init=False)

    def __post_init__(self) -> None:
        K = finite_vector("K", self.K, 3)
        K.setflags(write=False)
        object.__setattr__(self, "K", K)

    def n_states(self) -> int:
        """No internal state (static feedback)."""
        return 0

    def initial_state(self, x0: np.ndarray, ctx: ControlContext) -> np.ndarray:
        """Empty controller state, shape (0,)."""
        return np.zeros(0)

    def parameters(self, ctx: ControlContext) -> np.ndarray:
        """``p = [context_parameters(ctx), K]``, length ``N_CONTEXT_PARAMS + 3``."""
        return np.concatenate([context_parameters(ctx), self.K])

    def law(self, ctx: ControlContext) -> ca.Function:
        """``law(t, x[4], xc[0], z_ref, p[19]) -> (delta, xc_dot[0], theta_d)`` (Eqs. 9-10, 15).

        The graph depends only on ``ctx.model`` (all numbers are in ``p``), so it is built
        once per model and shared.
        """
        hit = _LAWS.get(id(ctx.model))
        if hit is not None and hit[0] is ctx.model:
            return hit[1]
        law = _hinf_law(ctx)
        _LAWS[id(ctx.model)] = (ctx.model, law)
        return law


_LAWS: dict[int, tuple[object, ca.Function]] = {}


def _hinf_law(ctx: ControlContext) -> ca.Function:
    """Build the H-inf law Function of :meth:`HinfController.law`."""
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", 4)
    xc = ca.SX.sym("xc", 0, 1)
    z_ref = ca.SX.sym("z_ref")
    p = ca.SX.sym("p", N_CONTEXT_PARAMS + 3)
    cs = context_symbols(p)
    K = ca.reshape(p[N_CONTEXT_PARAMS : N_CONTEXT_PARAMS + 3], 1, 3)
    w, q, theta, z = x[0], x[1], x[2], x[3]
    x3 = x[:3]
    theta_d = theta_d_expr(z, z_ref, w, cs.U, cs.theta_I, cs.K_z)
    e = ca.vertcat(w, q, theta - theta_d)
    f = ctx.model.drift(x3, cs.U) - ca.mtimes(cs.A, x3)
    u = ca.mtimes(K, e) - ca.mtimes(cs.B_pinv, f)
    delta = ca.fmin(ca.fmax(u, -cs.stern_limit), cs.stern_limit)
    return ca.Function(
        "hinf_law",
        [t, x, xc, z_ref, p],
        [delta, ca.SX(0, 1), theta_d],
        ["t", "x", "xc", "z_ref", "p"],
        ["delta", "xc_dot", "theta_d"],
    )


def make_controller(name: str, scenario: Scenario, gain: Any = None, **options: Any) -> Controller:
    """Build a controller by name.

    Parameters
    ----------
    name : {"hinf", "foftsmc"}
        ``"hinf"``: :class:`HinfController` with ``gain`` or the scenario's gain.
        ``"foftsmc"``: ``auvcas.foftsmc.FOFTSMC(**options)``.
    scenario : Scenario
        Supplies the default gain of "hinf".
    gain : sequence of 3 floats, optional
        Gain K of "hinf" (ignored by "foftsmc").
    **options
        Constructor options of the FOFTSMC controller.

    Raises
    ------
    ValueError
        Unknown name (message lists the valid ones), bad gain, or FOFTSMC not available.
    """
    if name == "hinf":
        if options:
            raise ValueError(f"controller 'hinf' takes no options, got {sorted(options)}")
        K = scenario.K if gain is None else gain
        return HinfController(K)
    if name == "foftsmc":
        try:
            from auvcas.foftsmc import FOFTSMC
        except ImportError:
            raise ValueError("controller 'foftsmc' is not available") from None
        return FOFTSMC(**options)
    raise ValueError(f"unknown controller {name!r}; valid names: {', '.join(CONTROLLER_NAMES)}")
