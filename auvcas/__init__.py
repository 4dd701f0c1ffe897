"""auvcas: robust depth control of autonomous underwater vehicles in the diving plane.

A CasADi model of the paper's diving-plane dynamics (Eqs. 2-5) with the surge speed as
a symbolic parameter, exact linearisation (Eq. 12), H-infinity state-feedback gains from
LMIs (Theorems 2-4) with certificates re-checked outside the solver, and closed-loop
simulation through CasADi integrators and generated C.
"""

from __future__ import annotations

from auvcas import design
from auvcas.campaign.montecarlo import CampaignResult, CampaignSpec, run_campaign
from auvcas.control.foftsmc import FOFTSMC
from auvcas.control.fractional import OustaloupFilter
from auvcas.control.hinf import HinfController
from auvcas.control.scheduled_hinf import ScheduledHinf
from auvcas.core._deprecate import deprecated_getattr
from auvcas.core._io import write_json
from auvcas.core._memo import clear_caches
from auvcas.core.errors import AuvcasError, CodegenError, SimulationError, SynthesisError
from auvcas.design import lmi
from auvcas.design.certificate import Certificate, hinf_norm
from auvcas.design.lmi import AnalysisResult, SynthesisResult, Theorem
from auvcas.design.options import LMIOptions
from auvcas.design.schedule import GainSchedule, design_schedule, load_schedule
from auvcas.export.statespace import to_statespace
from auvcas.model.actuator import Actuator, Fault
from auvcas.model.dynamics import STATE_LABELS, DivingPlaneModel, LinearPlant
from auvcas.model.speed import SpeedProfile
from auvcas.model.vehicle import Vehicle, paper_vehicle
from auvcas.sim.controllers import make_controller
from auvcas.sim.metrics import (
    MissionMetrics,
    StepMetrics,
    mission_metrics,
    step_metrics,
)
from auvcas.sim.sampled import Realism, Sensors, simulate_realistic
from auvcas.sim.scenarios import DepthCommand, Scenario, resolve_gain, scenario
from auvcas.sim.simulation import SimulationResult, simulate
from auvcas.studies import tradeoff
from auvcas.studies.paper_audit import PaperAudit, audit_paper_results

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
    "LMIOptions",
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
    "DepthCommand",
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
    "to_statespace",
]

#: Public names renamed for one word per concept, kept importable for one release:
#: old name -> (module, new name).  "schedule" names a gain table only.
_DEPRECATED: dict[str, tuple[str, str]] = {
    "DepthSchedule": ("auvcas.sim.scenarios", "DepthCommand"),
    # "sampled" names sampled-data control only; Monte Carlo values are draws.
    "SAMPLED_FIELDS": ("auvcas.campaign.draws", "DRAWN_FIELDS"),
    "SAMPLE_NAMES": ("auvcas.campaign.draws", "DRAW_NAMES"),
    "CampaignSamples": ("auvcas.campaign.draws", "CampaignDraws"),
    "SamplingLaw": ("auvcas.campaign.draws", "DrawLaw"),
    "sample_campaign": ("auvcas.campaign.draws", "draw_campaign"),
    "sampled_scenario": ("auvcas.campaign.draws", "drawn_scenario"),
    # The realism variants are presets, not scenarios.
    "REALISM_SCENARIOS": ("auvcas.sim.sampled", "REALISM_PRESETS"),
    "realism_scenario": ("auvcas.sim.sampled", "realism_preset"),
    "SCENARIO_RATE": ("auvcas.sim.sampled", "PRESET_RATE"),
    "SCENARIO_FAULT_TIME": ("auvcas.sim.sampled", "PRESET_FAULT_TIME"),
    # The four library loaders read compiled_<what>.
    "batch_library": ("auvcas.codegen.batch_lib", "compiled_batch"),
}


__getattr__ = deprecated_getattr("auvcas", _DEPRECATED)
