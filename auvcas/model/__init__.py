"""The vehicle and its physics: parameters, presets, vehicle files, the CasADi diving-plane
dynamics, trim, disturbances, the stern actuator and the surge-speed profile.
"""

from __future__ import annotations

from auvcas.model.actuator import (
    ACTUATOR_LAYOUT,
    DEFAULT_RATE_LIMIT,
    DEFAULT_TAU,
    Actuator,
    Fault,
    FaultKind,
    fin_expressions,
    parse_fault,
)
from auvcas.model.disturbance import (
    DisturbanceModel,
    UncertaintyModel,
)
from auvcas.model.dynamics import (
    STATE_LABELS,
    DivingPlaneModel,
    LinearizationMethod,
    LinearPlant,
    ModelFamily,
    features,
    model_family,
)
from auvcas.model.presets import (
    GRAVITY,
    PRESETS,
    preset_summary,
    remus100,
)
from auvcas.model.speed import (
    SpeedProfile,
    parse_knot_pairs,
    parse_speed_profile,
)
from auvcas.model.trim import (
    RESIDUAL_TOL,
    Trim,
    TrimError,
)
from auvcas.model.vehicle import (
    FEATURES,
    VEHICLE_LAYOUT,
    Vehicle,
    paper_vehicle,
    vehicle_coefficients,
)
from auvcas.model.vehicle_file import (
    FIELD_DOCS,
    dumps_vehicle,
    get_vehicle,
    load_vehicle,
    loads_vehicle,
    template,
    vehicle_from_mapping,
)

__all__ = [
    "FEATURES",
    "VEHICLE_LAYOUT",
    "Vehicle",
    "paper_vehicle",
    "vehicle_coefficients",
    "GRAVITY",
    "PRESETS",
    "preset_summary",
    "remus100",
    "FIELD_DOCS",
    "dumps_vehicle",
    "get_vehicle",
    "load_vehicle",
    "loads_vehicle",
    "template",
    "vehicle_from_mapping",
    "STATE_LABELS",
    "DivingPlaneModel",
    "features",
    "LinearPlant",
    "LinearizationMethod",
    "ModelFamily",
    "model_family",
    "RESIDUAL_TOL",
    "Trim",
    "TrimError",
    "DisturbanceModel",
    "UncertaintyModel",
    "ACTUATOR_LAYOUT",
    "DEFAULT_RATE_LIMIT",
    "DEFAULT_TAU",
    "Actuator",
    "Fault",
    "FaultKind",
    "fin_expressions",
    "parse_fault",
    "SpeedProfile",
    "parse_knot_pairs",
    "parse_speed_profile",
]
