"""Studies built on the layers below: reproduce, the extended study, another vehicle, the
speed ramp, the guidance sensitivity, the effort trade-off and the paper audit.
"""

from __future__ import annotations

from auvcas.studies.extended import (
    CONTROLLERS,
    TAIL,
    ExtendedRow,
    run_extended,
    write_extended,
)
from auvcas.studies.paper_audit import (
    CaseAudit,
    LMICheck,
    PaperAudit,
    audit_paper_results,
    format_values,
)
from auvcas.studies.ramp import (
    RAMP_PROFILE,
    FrozenSpeedLoop,
    RampComparison,
    RampRun,
    compare_on_ramp,
)
from auvcas.studies.reproduce import (
    SCENARIOS,
    ReproduceOptions,
    Reproduction,
    RunRecord,
    run_reproduction,
)
from auvcas.studies.reproduce_report import prepare_output_dir, write_outputs
from auvcas.studies.sensitivity import (
    SensitivityRow,
    sensitivity_markdown,
    settling_sensitivity,
)
from auvcas.studies.tradeoff import (
    EffortRow,
    EffortSweep,
    effort_sweep,
    input_margins,
    parse_sweep,
)
from auvcas.studies.vehicle import (
    StudyRun,
    VehicleStudy,
    run_vehicle_study,
    scaled_uncertainty,
    write_study,
)

__all__ = [
    "SCENARIOS",
    "ReproduceOptions",
    "Reproduction",
    "RunRecord",
    "prepare_output_dir",
    "run_reproduction",
    "write_outputs",
    "CONTROLLERS",
    "TAIL",
    "ExtendedRow",
    "run_extended",
    "write_extended",
    "StudyRun",
    "VehicleStudy",
    "run_vehicle_study",
    "scaled_uncertainty",
    "write_study",
    "RAMP_PROFILE",
    "FrozenSpeedLoop",
    "RampComparison",
    "RampRun",
    "compare_on_ramp",
    "SensitivityRow",
    "settling_sensitivity",
    "sensitivity_markdown",
    "EffortRow",
    "EffortSweep",
    "effort_sweep",
    "input_margins",
    "parse_sweep",
    "CaseAudit",
    "LMICheck",
    "PaperAudit",
    "audit_paper_results",
    "format_values",
]
