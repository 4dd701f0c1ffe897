"""The interface every closed-loop controller implements (H-infinity, FOFTSMC, ...).

A controller is a description, not a running object: it returns a CasADi Function that
the simulation backends (CVODES, RK4, generated C) compose with the plant.  Controller
states (e.g. fractional-order filter states) are integrated together with the plant.

So that one compiled C library serves every gain, surge speed and guidance setting, the
numbers of a run enter the law through a parameter vector ``p`` rather than as
constants: the Function graph depends only on the controller's *type* and structural
options (e.g. a filter order).  ``p`` starts with the context block of
:func:`context_parameters` (surge, guidance, stern limit, design plant) and continues with
the controller's own numbers (gains).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import casadi as ca
import numpy as np

from auvcas.guidance import Guidance
from auvcas.model import DivingPlaneModel, LinearPlant

__all__ = [
    "N_CONTEXT_PARAMS",
    "ContextSymbols",
    "ControlContext",
    "Controller",
    "context_parameters",
    "context_symbols",
]


@dataclass(frozen=True)
class ControlContext:
    """What a controller may know about the run it is placed in.

    Attributes
    ----------
    model : DivingPlaneModel
        The nonlinear model (its Functions: ``dynamics``, ``drift``, ``input_matrix``).
    surge : float
        Surge speed U of the run [m/s].
    plant : LinearPlant
        Design plant (A, B, C); by default the Jacobian at the origin at ``surge``.
    guidance : Guidance
        Theorem-1 guidance (theta_I, K_z).
    stern_limit : float
        Stern-plane saturation [rad].
    """

    model: DivingPlaneModel
    surge: float
    plant: LinearPlant
    guidance: Guidance
    stern_limit: float


#: Length of the context block at the start of every controller parameter vector:
#: U, theta_I, K_z, stern_limit, A (9, row-major), B_pinv (3).
N_CONTEXT_PARAMS = 16


def context_parameters(ctx: ControlContext) -> np.ndarray:
    """Numeric context block ``[U, theta_I, K_z, stern_limit, A.ravel(), B_pinv.ravel()]``."""
    return np.concatenate(
        [
            [ctx.surge, ctx.guidance.theta_I, ctx.guidance.K_z, ctx.stern_limit],
            np.asarray(ctx.plant.A, float).ravel(),
            np.asarray(ctx.plant.B_pinv, float).ravel(),
        ]
    )


@dataclass(frozen=True)
class ContextSymbols:
    """Symbolic views of the context block (see :func:`context_symbols`)."""

    U: Any
    theta_I: Any
    K_z: Any
    stern_limit: Any
    A: Any  # 3x3
    B_pinv: Any  # 1x3


def context_symbols(p: Any) -> ContextSymbols:
    """Split the first :data:`N_CONTEXT_PARAMS` entries of a symbolic ``p`` into named parts."""
    return ContextSymbols(
        U=p[0],
        theta_I=p[1],
        K_z=p[2],
        stern_limit=p[3],
        A=ca.reshape(p[4:13], 3, 3).T,  # row-major in p, CasADi reshapes column-major
        B_pinv=ca.reshape(p[13:16], 1, 3),
    )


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

    def parameters(self, ctx: ControlContext) -> np.ndarray:
        """Numeric parameter vector ``p``: :func:`context_parameters` then own numbers."""
        ...

    def law(self, ctx: ControlContext) -> ca.Function:
        """The control law as a CasADi Function.

        Signature ``law(t, x[4], xc[n], z_ref, p[n_p]) -> (delta, xc_dot[n], theta_d)``
        with ``delta`` the *saturated* stern angle [rad], ``xc_dot`` the controller-state
        derivative and ``theta_d`` the desired pitch [rad] (for recording).  Inputs named
        ``t, x, xc, z_ref, p``; outputs ``delta, xc_dot, theta_d``.  With ``n = 0`` use a
        0-by-1 ``xc``.  Numbers of the run come from ``p`` (use :func:`context_symbols`),
        never baked in, so that the graph -- and the generated C -- depends only on the
        controller type and ``ctx.model``'s vehicle.  No callbacks or external calls: it
        must be code-generatable.
        """
        ...
