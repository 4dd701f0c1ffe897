"""State estimation from real sensors: sensor sets, Kalman and extended Kalman filters.

The estimators carry, beside ``(w, q, theta, z)``, two disturbance states (random-walk
heave and pitch accelerations) so that a law cancelling their estimate tracks depth
without offset.  The package sits beside :mod:`auvcas.control` and :mod:`auvcas.design`:
it knows the model, not the laws; :mod:`auvcas.sim` joins the two in the sampled loop.
"""

from auvcas.estimation.certificate import (
    OutputFeedbackCertificate,
    discrete_hinf_norm,
    output_feedback_certificate,
)
from auvcas.estimation.kalman import (
    ESTIMATORS,
    EstimatorDivergence,
    KalmanDesign,
    KalmanFilter,
    kalman_design,
    observability,
)
from auvcas.estimation.model import AUGMENTED_LABELS, DEFAULT_NOISE, NoiseModel, discretize
from auvcas.estimation.sensors import (
    CHANNELS,
    DEFAULT_SENSORS,
    DEFAULT_SIGMA,
    SIGMA_SOURCES,
    SensorChannel,
    SensorSet,
    SigmaSource,
    parse_sensors,
)
from auvcas.estimation.target import Target, law_offsets, trim_target

__all__ = [
    "AUGMENTED_LABELS",
    "CHANNELS",
    "DEFAULT_NOISE",
    "DEFAULT_SENSORS",
    "DEFAULT_SIGMA",
    "ESTIMATORS",
    "EstimatorDivergence",
    "KalmanDesign",
    "KalmanFilter",
    "NoiseModel",
    "OutputFeedbackCertificate",
    "SIGMA_SOURCES",
    "SensorChannel",
    "SensorSet",
    "SigmaSource",
    "Target",
    "discrete_hinf_norm",
    "discretize",
    "kalman_design",
    "law_offsets",
    "observability",
    "output_feedback_certificate",
    "parse_sensors",
    "trim_target",
]
