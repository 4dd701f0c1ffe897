"""State estimation from real sensors: sensor sets, Kalman and extended Kalman filters.

The estimators carry, beside ``(w, q, theta, z)``, two disturbance states (random-walk
heave and pitch accelerations) so that a law cancelling their estimate tracks depth
without offset.  The package sits beside :mod:`auvcas.control` and :mod:`auvcas.design`:
it knows the model, not the laws; :mod:`auvcas.sim` joins the two in the sampled loop.
"""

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

__all__ = [
    "CHANNELS",
    "DEFAULT_SENSORS",
    "DEFAULT_SIGMA",
    "SIGMA_SOURCES",
    "SensorChannel",
    "SensorSet",
    "SigmaSource",
    "parse_sensors",
]
