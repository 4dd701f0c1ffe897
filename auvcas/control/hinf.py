"""The H-infinity state-feedback depth controller (paper Eqs. 9-10).

:class:`HinfController` is the paper's inner loop ``delta = sat(K e - B+ f(x))`` with
``e = (w, q, theta - theta_D)``, ``theta_D`` from the Theorem-1 guidance and
``f(x) = F(x) - A x`` the drift that the design matrix A does not capture.  It implements
:class:`auvcas.control.base.Controller`: its CasADi law takes every number of the run
(guidance, stern limit, the controller's vehicle model, gain) from the parameter vector
``p`` and the surge speed from its input ``U``, so one compiled C library serves every
vehicle, gain and speed.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from auvcas.control.base import (
    ControlContext,
    context_symbols,
    controller_layout,
    hinf_command,
    law_function,
    law_symbols,
)
from auvcas.core._validate import finite_vector
from auvcas.core.layout import Layout

__all__ = [
    "HINF_LAYOUT",
    "HinfController",
    "hinf_law",
]

#: Layout of :class:`HinfController`'s parameter vector: the context, then the gain.
HINF_LAYOUT = controller_layout("hinf", [("K", 3)])


@dataclass(frozen=True)
class HinfController:
    """LMI H-infinity state feedback with nonlinearity cancellation (paper Eqs. 9-10).

    ``delta = sat(K e - B+ f(x))``, ``e = (w, q, theta - theta_D)``,
    ``theta_D = theta_I tanh(K_z (z - z_D)) + atan(w / U)`` (Eq. 15),
    ``f(x) = F(x) - A x`` with ``F`` the controller model's (w, q, theta) drift and ``A``
    the design matrix, ``B+`` the pseudo-inverse of the design ``B`` (Remark 5), ``sat`` the
    stern limit.  ``A``, ``B``, ``F`` and ``atan(w / U)`` are evaluated at the measured
    surge speed ``U(t)``; the gain is fixed.  The gain multiplies the error ``e``, not
    ``x``: since ``theta_D`` contains ``atan(w/U) ~ w/U``, the loop closed near the origin
    is ``A + B K T`` with ``e = T x``, the loop the default design certifies.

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

    def layout(self) -> Layout:
        """:data:`HINF_LAYOUT`."""
        return HINF_LAYOUT

    def parameters(self, ctx: ControlContext) -> np.ndarray:
        """``p`` packed by :data:`HINF_LAYOUT` (context, then ``K``)."""
        return HINF_LAYOUT.pack(ctx=ctx.context(), K=self.K)

    def law(self) -> ca.Function:
        """``law(t, x[4], xc[0], z_ref, U, p) -> (delta, xc_dot[0], theta_d)`` (Eqs. 9-10, 15).

        The graph holds no numbers (all are in ``p`` and ``U``): one per process.
        """
        return hinf_law()


@functools.cache
def hinf_law() -> ca.Function:
    """The H-inf law Function of :meth:`HinfController.law` (built once)."""
    s = law_symbols(HINF_LAYOUT.size)
    pu = HINF_LAYOUT.unpack(s.p)
    delta, theta_d = hinf_command(s.x, s.z_ref, s.U, context_symbols(pu.ctx, s.U), pu.K.T)
    return law_function("hinf_law", s, delta, ca.SX(0, 1), theta_d)
