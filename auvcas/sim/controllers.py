"""The controller registry: :func:`make_controller` builds a depth controller by name.

It lives in :mod:`auvcas.sim` because the "hinf" default gain comes from the scenario
(:func:`auvcas.sim.scenarios.resolve_gain`); the laws themselves are in :mod:`auvcas.control`.
"""

from __future__ import annotations

from typing import Any

from auvcas.control.base import Controller
from auvcas.control.foftsmc import FOFTSMC
from auvcas.control.hinf import HinfController
from auvcas.control.lqr import LQRDepth
from auvcas.control.open_loop import OpenLoop
from auvcas.control.pid import PIDAutopilot
from auvcas.control.scheduled_hinf import ScheduledHinf
from auvcas.core.names import ControllerName
from auvcas.sim.scenarios import Scenario, resolve_gain

__all__ = ["CONTROLLER_NAMES", "make_controller"]

#: Names accepted by :func:`make_controller`.
CONTROLLER_NAMES: tuple[str, ...] = tuple(str(n) for n in ControllerName)


def make_controller(name: str, scenario: Scenario, gain: Any = None, **options: Any) -> Controller:
    """Build a controller by name (:class:`auvcas.core.names.ControllerName`).

    Parameters
    ----------
    name : {"hinf", "hinf-scheduled", "foftsmc", "pid", "lqr", "open-loop"}
        ``"hinf"``: :class:`HinfController` with ``gain`` or the scenario's LMI gain.
        ``"hinf-scheduled"``: :class:`auvcas.control.scheduled_hinf.ScheduledHinf`
        ``(schedule=...)``.
        ``"foftsmc"``: :class:`auvcas.control.foftsmc.FOFTSMC` ``(**options)``.
        ``"pid"``: :meth:`auvcas.control.pid.PIDAutopilot.tuned` for the scenario's controller
        vehicle at its design speed ``(**options)``.
        ``"lqr"``: :meth:`auvcas.control.lqr.LQRDepth.tuned` (LQI by ``control.lqr``) for the
        scenario's controller vehicle at its design speed ``(**options)``.
        ``"open-loop"``: :class:`auvcas.control.open_loop.OpenLoop` ``(knots=...)``, the stern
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
    if name == ControllerName.LQR:
        return LQRDepth.tuned(scenario.controller_vehicle, scenario.surge, **options)
    if "knots" not in options:
        raise ValueError("controller 'open-loop' needs a stern profile (knots=...)")
    return OpenLoop(options.pop("knots"), **options)
