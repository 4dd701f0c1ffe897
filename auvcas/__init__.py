"""auvcas: robust depth control of autonomous underwater vehicles in the diving plane.

A CasADi model of the paper's diving-plane dynamics (Eqs. 2-5) with the surge speed as
a symbolic parameter, exact linearisation (Eq. 12), H-infinity state-feedback gains from
LMIs (Theorems 2-4) with certificates re-checked outside the solver, and closed-loop
simulation through CasADi integrators and generated C.
"""

from __future__ import annotations

from auvcas import design, lmi, tradeoff
from auvcas._io import write_json
from auvcas._memo import clear_caches
from auvcas.actuator import Actuator, Fault
from auvcas.certificate import Certificate, hinf_norm
from auvcas.controllers import HinfController, make_controller
from auvcas.errors import AuvcasError, CodegenError, SimulationError, SynthesisError
from auvcas.foftsmc import FOFTSMC
from auvcas.fractional import OustaloupFilter
from auvcas.lmi import AnalysisResult, SynthesisResult, Theorem
from auvcas.metrics import (
    MissionMetrics,
    StepMetrics,
    mission_metrics,
    step_metrics,
)
from auvcas.model import STATE_LABELS, DivingPlaneModel, LinearPlant
from auvcas.montecarlo import CampaignResult, CampaignSpec, run_campaign
from auvcas.paper_audit import PaperAudit, audit_paper_results
from auvcas.sampled import Realism, Sensors, simulate_realistic
from auvcas.scenarios import DepthSchedule, Scenario, resolve_gain, scenario
from auvcas.schedule import GainSchedule, design_schedule, load_schedule
from auvcas.scheduled import ScheduledHinf
from auvcas.simulate import SimulationResult, simulate
from auvcas.speed import SpeedProfile
from auvcas.vehicle import Vehicle, paper_vehicle

__version__ = "0.1.0"

__all__ = [
    "Actuator",
    "Fault",
    "Realism",
    "Sensors",
    "simulate_realistic",
    "AnalysisResult",
    "Certificate",
    "PaperAudit",
    "SynthesisResult",
    "audit_paper_results",
    "hinf_norm",
    "lmi",
    "clear_caches",
    "write_json",
    "SpeedProfile",
    "design",
    "tradeoff",
    "Theorem",
    "STATE_LABELS",
    "AuvcasError",
    "CodegenError",
    "DivingPlaneModel",
    "LinearPlant",
    "SimulationError",
    "SynthesisError",
    "Vehicle",
    "paper_vehicle",
    "DepthSchedule",
    "Scenario",
    "scenario",
    "resolve_gain",
    "HinfController",
    "make_controller",
    "GainSchedule",
    "ScheduledHinf",
    "design_schedule",
    "load_schedule",
    "SimulationResult",
    "simulate",
    "MissionMetrics",
    "StepMetrics",
    "mission_metrics",
    "step_metrics",
    "FOFTSMC",
    "OustaloupFilter",
    "CampaignSpec",
    "CampaignResult",
    "run_campaign",
]
