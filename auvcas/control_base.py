"""The interface every closed-loop controller implements (H-infinity, FOFTSMC, ...).

A controller is a description, not a running object: it returns a CasADi Function that
the simulation backends (CVODES, RK4, generated C) compose with the plant.  Controller
states (e.g. fractional-order filter states) are integrated together with the plant.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import casadi as ca
import numpy as np

from auvcas.guidance import Guidance
from auvcas.model import DivingPlaneModel, LinearPlant

__all__ = ["ControlContext", "Controller"]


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


@runtime_checkable
class Controller(Protocol):
    """Protocol of a closed-loop depth controller.

    Attributes
    ----------
    name : str
        Short identifier (``"hinf"``, ``"foftsmc"``).
    """

    name: str

    def n_states(self, ctx: ControlContext) -> int:
        """Number of internal controller states integrated with the plant (0 if none)."""
        ...

    def initial_state(self, x0: np.ndarray, ctx: ControlContext) -> np.ndarray:
        """Initial controller state, shape ``(n_states,)``, given plant state ``x0`` (4,)."""
        ...

    def law(self, ctx: ControlContext) -> ca.Function:
        """The control law as a CasADi Function.

        Signature ``law(t, x[4], xc[n], z_ref) -> (delta, xc_dot[n], theta_d)`` with
        ``delta`` the *saturated* stern angle [rad], ``xc_dot`` the controller-state
        derivative and ``theta_d`` the desired pitch [rad] (for recording).  Inputs named
        ``t, x, xc, z_ref``; outputs ``delta, xc_dot, theta_d``.  With ``n = 0`` use a
        0-by-1 ``xc``.  Built from ``SX`` or ``MX`` without callbacks or external calls so
        that it can be code-generated.
        """
        ...
