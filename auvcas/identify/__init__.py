"""System identification: a vehicle's coefficients from its own logs (multiple shooting + IPOPT).

Logs (:mod:`~auvcas.identify.log`), synthetic logs from simulated trajectories
(:mod:`~auvcas.identify.synthetic`), the fit (:mod:`~auvcas.identify.fit`,
:mod:`~auvcas.identify.identification`), its uncertainty (:mod:`~auvcas.identify.uncertainty`),
validation on a held-out log (:mod:`~auvcas.identify.validation`) and the vehicle file out
(:mod:`~auvcas.identify.output`).  Workflow: docs/identification.md.
"""

from __future__ import annotations

from auvcas.identify.fit import ACCEPTED_STATUSES, FitOptions, IdentificationError
from auvcas.identify.identification import Identification, identify
from auvcas.identify.log import CHANNELS, OUTPUTS, FlightLog, dumps_log, load_log, parse_log
from auvcas.identify.output import dumps_identified_vehicle, write_identification
from auvcas.identify.parameters import IDENTIFIABLE_FIELDS, parse_free
from auvcas.identify.synthetic import log_from_arrays, log_from_result, log_from_trajectory
from auvcas.identify.uncertainty import Direction
from auvcas.identify.validation import Validation, plot_validation, predict, validate

__all__ = [
    "ACCEPTED_STATUSES",
    "CHANNELS",
    "IDENTIFIABLE_FIELDS",
    "OUTPUTS",
    "Direction",
    "FitOptions",
    "FlightLog",
    "Identification",
    "IdentificationError",
    "Validation",
    "dumps_identified_vehicle",
    "dumps_log",
    "identify",
    "load_log",
    "log_from_arrays",
    "log_from_result",
    "log_from_trajectory",
    "parse_free",
    "parse_log",
    "plot_validation",
    "predict",
    "validate",
    "write_identification",
]
