"""auvcas: robust depth control of autonomous underwater vehicles in the diving plane.

A CasADi model of the paper's diving-plane dynamics (Eqs. 2-5) with the surge speed as
a symbolic parameter, exact linearisation (Eq. 12), H-infinity state-feedback gains from
LMIs (Theorems 2-4) with certificates re-checked outside the solver, and closed-loop
simulation through CasADi integrators and generated C.
"""

from __future__ import annotations

from auvcas.core._deprecate import deprecated_getattr
from auvcas.core._lazy import lazy_exports

#: Public name -> where it lives; each loads on first access (PEP 562).
_EXPORTS: dict[str, str] = {
    "design": "auvcas.design",
    "CampaignResult": "auvcas.campaign.montecarlo:CampaignResult",
    "CampaignSpec": "auvcas.campaign.montecarlo:CampaignSpec",
    "run_campaign": "auvcas.campaign.montecarlo:run_campaign",
    "FOFTSMC": "auvcas.control.foftsmc:FOFTSMC",
    "OustaloupFilter": "auvcas.control.fractional:OustaloupFilter",
    "HinfController": "auvcas.control.hinf:HinfController",
    "ScheduledHinf": "auvcas.control.scheduled_hinf:ScheduledHinf",
    "write_json": "auvcas.core._io:write_json",
    "clear_caches": "auvcas.core._memo:clear_caches",
    "AuvcasError": "auvcas.core.errors:AuvcasError",
    "CodegenError": "auvcas.core.errors:CodegenError",
    "SimulationError": "auvcas.core.errors:SimulationError",
    "SynthesisError": "auvcas.core.errors:SynthesisError",
    "lmi": "auvcas.design.lmi",
    "Certificate": "auvcas.design.certificate:Certificate",
    "hinf_norm": "auvcas.design.certificate:hinf_norm",
    "AnalysisResult": "auvcas.design.lmi:AnalysisResult",
    "SynthesisResult": "auvcas.design.lmi:SynthesisResult",
    "Theorem": "auvcas.design.lmi:Theorem",
    "LMIOptions": "auvcas.design.options:LMIOptions",
    "GainSchedule": "auvcas.design.schedule:GainSchedule",
    "design_schedule": "auvcas.design.schedule:design_schedule",
    "load_schedule": "auvcas.design.schedule:load_schedule",
    "to_statespace": "auvcas.export.statespace:to_statespace",
    "Actuator": "auvcas.model.actuator:Actuator",
    "Fault": "auvcas.model.actuator:Fault",
    "STATE_LABELS": "auvcas.model.dynamics:STATE_LABELS",
    "DivingPlaneModel": "auvcas.model.dynamics:DivingPlaneModel",
    "LinearPlant": "auvcas.model.dynamics:LinearPlant",
    "SpeedProfile": "auvcas.model.speed:SpeedProfile",
    "Vehicle": "auvcas.model.vehicle:Vehicle",
    "paper_vehicle": "auvcas.model.vehicle:paper_vehicle",
    "make_controller": "auvcas.sim.controllers:make_controller",
    "MissionMetrics": "auvcas.sim.metrics:MissionMetrics",
    "StepMetrics": "auvcas.sim.metrics:StepMetrics",
    "mission_metrics": "auvcas.sim.metrics:mission_metrics",
    "step_metrics": "auvcas.sim.metrics:step_metrics",
    "Realism": "auvcas.sim.sampled:Realism",
    "Sensors": "auvcas.sim.sampled:Sensors",
    "simulate_realistic": "auvcas.sim.sampled:simulate_realistic",
    "DepthCommand": "auvcas.sim.scenarios:DepthCommand",
    "Scenario": "auvcas.sim.scenarios:Scenario",
    "resolve_gain": "auvcas.sim.scenarios:resolve_gain",
    "scenario": "auvcas.sim.scenarios:scenario",
    "SimulationResult": "auvcas.sim.simulation:SimulationResult",
    "simulate": "auvcas.sim.simulation:simulate",
    "tradeoff": "auvcas.studies.tradeoff",
    "PaperAudit": "auvcas.studies.paper_audit:PaperAudit",
    "audit_paper_results": "auvcas.studies.paper_audit:audit_paper_results",
}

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


_deprecated_getattr = deprecated_getattr("auvcas", _DEPRECATED)

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, fallback=_deprecated_getattr)
