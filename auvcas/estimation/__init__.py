"""State estimation from real sensors: sensor sets, Kalman and extended Kalman filters.

The estimators carry, beside ``(w, q, theta, z)``, two disturbance states (random-walk
heave and pitch accelerations) so that a law cancelling their estimate tracks depth
without offset.  The package sits beside :mod:`auvcas.control` and :mod:`auvcas.design`:
it knows the model, not the laws; :mod:`auvcas.sim` joins the two in the sampled loop.
"""

from __future__ import annotations

from auvcas.core._lazy import lazy_exports

#: Public name -> where it lives; each loads on first access (PEP 562).
_EXPORTS: dict[str, str] = {
    "OutputFeedbackCertificate": "auvcas.estimation.certificate:OutputFeedbackCertificate",
    "discrete_hinf_norm": "auvcas.estimation.certificate:discrete_hinf_norm",
    "output_feedback_certificate": "auvcas.estimation.certificate:output_feedback_certificate",
    "ESTIMATORS": "auvcas.estimation.kalman:ESTIMATORS",
    "EstimatorDivergence": "auvcas.estimation.kalman:EstimatorDivergence",
    "EstimatorName": "auvcas.estimation.kalman:EstimatorName",
    "KalmanDesign": "auvcas.estimation.kalman:KalmanDesign",
    "KalmanFilter": "auvcas.estimation.kalman:KalmanFilter",
    "kalman_design": "auvcas.estimation.kalman:kalman_design",
    "observability": "auvcas.estimation.kalman:observability",
    "AUGMENTED_LABELS": "auvcas.estimation.model:AUGMENTED_LABELS",
    "DEFAULT_NOISE": "auvcas.estimation.model:DEFAULT_NOISE",
    "DiscreteModel": "auvcas.estimation.model:DiscreteModel",
    "NoiseModel": "auvcas.estimation.model:NoiseModel",
    "augmented_rhs": "auvcas.estimation.model:augmented_rhs",
    "discretize": "auvcas.estimation.model:discretize",
    "linear_model": "auvcas.estimation.model:linear_model",
    "rk4_step": "auvcas.estimation.model:rk4_step",
    "CHANNELS": "auvcas.estimation.sensors:CHANNELS",
    "DEFAULT_SENSORS": "auvcas.estimation.sensors:DEFAULT_SENSORS",
    "DEFAULT_SIGMA": "auvcas.estimation.sensors:DEFAULT_SIGMA",
    "SIGMA_SOURCES": "auvcas.estimation.sensors:SIGMA_SOURCES",
    "SensorChannel": "auvcas.estimation.sensors:SensorChannel",
    "SensorSet": "auvcas.estimation.sensors:SensorSet",
    "SigmaSource": "auvcas.estimation.sensors:SigmaSource",
    "parse_sensors": "auvcas.estimation.sensors:parse_sensors",
    "Target": "auvcas.estimation.target:Target",
    "law_offsets": "auvcas.estimation.target:law_offsets",
    "trim_target": "auvcas.estimation.target:trim_target",
}

__all__ = list(_EXPORTS)

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
