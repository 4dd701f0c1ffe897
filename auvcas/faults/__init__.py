"""Fault-tolerant depth control: parity residual, detection and isolation, accommodation.

:mod:`~auvcas.faults.residual` turns measurements and commands into a residual,
:mod:`~auvcas.faults.detector` raises the alarm and names the fault, and
:mod:`~auvcas.faults.ftc` is the ``hinf-ftc`` sampled-data controller that switches to the
reliable gain (:mod:`auvcas.design.reliable`) on a loss of effectiveness and commands the
emergency ascent on a stuck or hard-over fin.
"""

from auvcas.faults.detector import Detection, DetectorSettings, FaultDetector, isolate
from auvcas.faults.residual import ParityResidual, ResidualGenerator, ResidualSample

__all__ = [
    "Detection",
    "DetectorSettings",
    "FaultDetector",
    "ParityResidual",
    "ResidualGenerator",
    "ResidualSample",
    "isolate",
]
