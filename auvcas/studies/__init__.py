"""Studies built on the layers below: reproduce, the extended study, another vehicle, the
speed ramp, the guidance sensitivity, the effort trade-off and the paper audit.
"""

from __future__ import annotations

from auvcas.core._lazy import lazy_exports

#: Public name -> where it lives; each loads on first access (PEP 562).
_EXPORTS: dict[str, str] = {
    "CONTROLLERS": "auvcas.studies.extended:CONTROLLERS",
    "TAIL": "auvcas.studies.extended:TAIL",
    "ExtendedRow": "auvcas.studies.extended:ExtendedRow",
    "run_extended": "auvcas.studies.extended:run_extended",
    "write_extended": "auvcas.studies.extended:write_extended",
    "CaseAudit": "auvcas.studies.paper_audit:CaseAudit",
    "LMICheck": "auvcas.studies.paper_audit:LMICheck",
    "PaperAudit": "auvcas.studies.paper_audit:PaperAudit",
    "audit_paper_results": "auvcas.studies.paper_audit:audit_paper_results",
    "format_values": "auvcas.studies.paper_audit:format_values",
    "RAMP_PROFILE": "auvcas.studies.ramp:RAMP_PROFILE",
    "FrozenSpeedLoop": "auvcas.studies.ramp:FrozenSpeedLoop",
    "RampComparison": "auvcas.studies.ramp:RampComparison",
    "RampRun": "auvcas.studies.ramp:RampRun",
    "compare_on_ramp": "auvcas.studies.ramp:compare_on_ramp",
    "SCENARIOS": "auvcas.studies.reproduce:SCENARIOS",
    "ReproduceOptions": "auvcas.studies.reproduce:ReproduceOptions",
    "Reproduction": "auvcas.studies.reproduce:Reproduction",
    "RunRecord": "auvcas.studies.reproduce:RunRecord",
    "run_reproduction": "auvcas.studies.reproduce:run_reproduction",
    "TABLE_COLUMNS": "auvcas.studies.reproduce_report:TABLE_COLUMNS",
    "prepare_output_dir": "auvcas.studies.reproduce_report:prepare_output_dir",
    "report_markdown": "auvcas.studies.reproduce_report:report_markdown",
    "results_dict": "auvcas.studies.reproduce_report:results_dict",
    "table_csv": "auvcas.studies.reproduce_report:table_csv",
    "table_markdown": "auvcas.studies.reproduce_report:table_markdown",
    "table_rows": "auvcas.studies.reproduce_report:table_rows",
    "write_figures": "auvcas.studies.reproduce_report:write_figures",
    "write_outputs": "auvcas.studies.reproduce_report:write_outputs",
    "SensitivityRow": "auvcas.studies.sensitivity:SensitivityRow",
    "settling_sensitivity": "auvcas.studies.sensitivity:settling_sensitivity",
    "sensitivity_markdown": "auvcas.studies.sensitivity:sensitivity_markdown",
    "EffortRow": "auvcas.studies.tradeoff:EffortRow",
    "EffortSweep": "auvcas.studies.tradeoff:EffortSweep",
    "effort_sweep": "auvcas.studies.tradeoff:effort_sweep",
    "input_margins": "auvcas.studies.tradeoff:input_margins",
    "parse_sweep": "auvcas.studies.tradeoff:parse_sweep",
    "StudyRun": "auvcas.studies.vehicle:StudyRun",
    "VehicleStudy": "auvcas.studies.vehicle:VehicleStudy",
    "run_vehicle_study": "auvcas.studies.vehicle:run_vehicle_study",
    "scaled_uncertainty": "auvcas.studies.vehicle:scaled_uncertainty",
    "write_study": "auvcas.studies.vehicle:write_study",
}

__all__ = list(_EXPORTS)

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
