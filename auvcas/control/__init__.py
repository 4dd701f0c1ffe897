"""Depth-control laws as CasADi Functions: the law base, the Theorem-1 guidance, H-infinity
(fixed and scheduled), PID, FOFTSMC with its fractional filter, and open loop.
"""

from __future__ import annotations

from auvcas.control.base import (
    CONTEXT_LAYOUT,
    ControlContext,
    Controller,
    LawSymbols,
    context_symbols,
    controller_layout,
    hinf_command,
    law_function,
    law_symbols,
    saturate,
)
from auvcas.control.foftsmc import (
    FOFTSMC,
    FOFTSMC_LAYOUT,
    GAIN_FIELDS,
    smooth_sig,
    smooth_sig_derivative,
)
from auvcas.control.fractional import (
    OustaloupFilter,
    OustaloupZPK,
    cascade_output,
    cascade_step,
    oustaloup_zpk,
)
from auvcas.control.guidance import (
    Guidance,
    theta_d_expr,
)
from auvcas.control.hinf import (
    HINF_LAYOUT,
    HinfController,
    hinf_law,
)
from auvcas.control.open_loop import (
    MAX_KNOTS,
    OpenLoop,
    open_loop_law,
    parse_stern_profile,
)
from auvcas.control.pid import (
    PID_LAYOUT,
    PIDAutopilot,
    PIDDesign,
    pid_law,
)
from auvcas.control.scheduled_hinf import (
    CAPACITIES,
    ScheduledHinf,
    scheduled_law,
    table_layout,
)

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
    "HINF_LAYOUT",
    "HinfController",
    "hinf_law",
    "Guidance",
    "theta_d_expr",
    "CAPACITIES",
    "ScheduledHinf",
    "scheduled_law",
    "table_layout",
    "PID_LAYOUT",
    "PIDAutopilot",
    "PIDDesign",
    "pid_law",
    "FOFTSMC",
    "FOFTSMC_LAYOUT",
    "GAIN_FIELDS",
    "smooth_sig",
    "smooth_sig_derivative",
    "OustaloupFilter",
    "OustaloupZPK",
    "cascade_output",
    "cascade_step",
    "oustaloup_zpk",
    "MAX_KNOTS",
    "OpenLoop",
    "open_loop_law",
    "parse_stern_profile",
]
