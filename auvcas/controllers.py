"""The H-infinity state-feedback depth controller (paper Eqs. 9-10) and the controller registry.

:class:`HinfController` is the paper's inner loop ``delta = sat(K e - B+ f(x))`` with
``e = (w, q, theta - theta_D)``, ``theta_D`` from the Theorem-1 guidance and
``f(x) = F(x) - A x`` the drift that the design matrix A does not capture.  It implements
:class:`auvcas.control_base.Controller`: its CasADi law takes every number of the run
(guidance, stern limit, the controller's vehicle model, gain) from the parameter vector
``p`` and the surge speed from its input ``U``, so one compiled C library serves every
vehicle, gain and speed.  :func:`make_controller` builds a
controller by name ("hinf", "foftsmc").
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from auvcas._validate import finite_vector
from auvcas.control_base import (
    ControlContext,
    Controller,
    context_symbols,
    controller_layout,
    hinf_command,
    law_function,
    law_symbols,
)
from auvcas.foftsmc import FOFTSMC
from auvcas.layout import Layout
from auvcas.names import ControllerName
from auvcas.open_loop import OpenLoop
from auvcas.pid import PIDAutopilot
from auvcas.scenarios import Scenario, resolve_gain
from auvcas.scheduled import ScheduledHinf

__all__ = [
    "CONTROLLER_NAMES",
    "HINF_LAYOUT",
    "HinfController",
    "hinf_law",
    "make_controller",
]

#: Names accepted by :func:`make_controller`.
CONTROLLER_NAMES: tuple[str, ...] = tuple(str(n) for n in ControllerName)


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


def make_controller(name: str, scenario: Scenario, gain: Any = None, **options: Any) -> Controller:
    """Build a controller by name (:class:`auvcas.names.ControllerName`).

    Parameters
    ----------
    name : {"hinf", "hinf-scheduled", "foftsmc", "pid", "open-loop"}
        ``"hinf"``: :class:`HinfController` with ``gain`` or the scenario's LMI gain.
        ``"hinf-scheduled"``: :class:`auvcas.scheduled.ScheduledHinf` ``(schedule=...)``.
        ``"foftsmc"``: :class:`auvcas.foftsmc.FOFTSMC` ``(**options)``.
        ``"pid"``: :meth:`auvcas.pid.PIDAutopilot.tuned` for the scenario's controller
        vehicle at its design speed ``(**options)``.
        ``"open-loop"``: :class:`auvcas.open_loop.OpenLoop` ``(knots=...)``, the stern
        angle held piecewise-constant from each knot.
    scenario : Scenario
        Supplies the default gain of "hinf" and the vehicle and speed of "pid".
    gain : sequence of 3 floats, optional
        Gain K of "hinf" (an error for the other controllers).
    **options
        Constructor options of the chosen controller.

    Raises
    ------
    ValueError
        Unknown name (the message lists the valid ones), bad gain or options.
    """
    if name not in CONTROLLER_NAMES:
        raise ValueError(f"unknown controller {name!r}; valid names: {', '.join(CONTROLLER_NAMES)}")
    if gain is not None and name != ControllerName.HINF:
        raise ValueError(f"a gain applies to controller 'hinf' only, not {name!r}")
    if name == ControllerName.HINF:
        if options:
            raise ValueError(f"controller 'hinf' takes no options, got {sorted(options)}")
        return HinfController(resolve_gain(scenario) if gain is None else gain)
    if name == ControllerName.HINF_SCHEDULED:  # options: schedule=GainSchedule
        return ScheduledHinf(**options)
    if name == ControllerName.FOFTSMC:
        return FOFTSMC(**options)
    if name == ControllerName.PID:
        return PIDAutopilot.tuned(scenario.controller_vehicle, scenario.surge, **options)
    if "knots" not in options:
        raise ValueError("controller 'open-loop' needs a stern profile (knots=...)")
    return OpenLoop(options.pop("knots"), **options)
