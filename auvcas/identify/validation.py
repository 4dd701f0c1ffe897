"""Validation on a held-out log: prediction error of a vehicle, per channel, and the figure.

A held-out log is not used by the fit.  :func:`predict` replays it with a given vehicle:
the logged stern angle and speed drive the model, and only the initial state of each
segment (:class:`auvcas.identify.fit.FitOptions` ``segment``) is fitted, the coefficients
fixed.  The RMS of ``logged - predicted`` per channel then compares with the sensor sigma
(the noise floor: a perfect model leaves RMS = sigma) and with the same figure for the base
vehicle.  :func:`plot_validation` draws logged against predicted.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from auvcas.identify.fit import FitOptions
from auvcas.identify.identification import identify
from auvcas.identify.log import OUTPUTS, FlightLog
from auvcas.model.vehicle import Vehicle

__all__ = ["Prediction", "Validation", "plot_validation", "predict", "validate"]

_LABELS = {"w": "w [m/s]", "q": "q [rad/s]", "theta": "theta [rad]", "z": "z [m]"}


@dataclass(frozen=True)
class Prediction:
    """A vehicle's replay of a log.

    Attributes
    ----------
    vehicle : str
    states : numpy.ndarray, shape (4, N)
        Predicted ``(w, q, theta, z)``.
    rms : dict of str to float
        RMS prediction error per measured channel (SI).
    status : str
        IPOPT status of the initial-state fit.
    """

    vehicle: str
    states: np.ndarray
    rms: dict[str, float]
    status: str


@dataclass(frozen=True)
class Validation:
    """Identified against base vehicle on one held-out log.

    Attributes
    ----------
    log : str
    identified, base : Prediction
    sigma : dict of str to float
        Sensor sigma per channel (the noise floor of the RMS).
    segment : float or None
        Prediction horizon [s] (segment length).
    """

    log: str
    identified: Prediction
    base: Prediction
    sigma: dict[str, float]
    segment: float | None

    def ratio(self) -> dict[str, float]:
        """RMS prediction error of the identified vehicle / sensor sigma, per channel."""
        return {c: self.identified.rms[c] / self.sigma[c] for c in self.identified.rms}

    def to_dict(self) -> dict:
        """JSON-ready."""
        return {
            "log": self.log,
            "segment_s": self.segment,
            "sigma": self.sigma,
            "rms_identified": self.identified.rms,
            "rms_base": self.base.rms,
            "rms_over_sigma_identified": self.ratio(),
            "rms_over_sigma_base": {c: self.base.rms[c] / self.sigma[c] for c in self.base.rms},
            "vehicle_identified": self.identified.vehicle,
            "vehicle_base": self.base.vehicle,
        }


def predict(vehicle: Vehicle, log: FlightLog, options: FitOptions | None = None) -> Prediction:
    """Replay ``log`` with ``vehicle`` (coefficients fixed, segment initial states fitted)."""
    options = dataclasses.replace(options or FitOptions(), biases=(), start=None)
    fit = identify([log], vehicle, (), options)
    X = fit.nodes[0]
    rms = {
        c: float(np.sqrt(np.mean((log.outputs[c] - X[OUTPUTS.index(c)]) ** 2)))
        for c in log.channels
    }
    return Prediction(vehicle.name, X, rms, fit.status)


def validate(
    identified: Vehicle, base: Vehicle, log: FlightLog, options: FitOptions | None = None
) -> Validation:
    """Prediction errors of ``identified`` and ``base`` on the held-out ``log``."""
    a = predict(identified, log, options)
    b = predict(base, log, options)
    seg = (options or FitOptions()).segment
    return Validation(log.name, a, b, dict(log.sigma), seg)


def plot_validation(val: Validation, log: FlightLog, path: str | Path | None = None):
    """Figure of logged vs predicted (identified and base) per channel.

    Returns the matplotlib figure; with ``path`` it is also written there (atomically) and
    closed.
    """
    import matplotlib.pyplot as plt

    from auvcas.core._io import atomic_write

    chans = log.channels
    fig, axes = plt.subplots(len(chans), 1, sharex=True, figsize=(8, 2.2 * len(chans)))
    axes = np.atleast_1d(axes)
    for ax, c in zip(axes, chans, strict=True):
        j = OUTPUTS.index(c)
        ax.plot(log.t, log.outputs[c], ".", ms=2, color="0.5", label="logged")
        ax.plot(log.t, val.base.states[j], "-", lw=1, color="tab:red",
                label=f"base {val.base.vehicle} (RMS {val.base.rms[c]:.3g})")  # fmt: skip
        rms, sig = val.identified.rms[c], val.sigma[c]
        ax.plot(log.t, val.identified.states[j], "-", lw=1, color="tab:blue",
                label=f"identified (RMS {rms:.3g}, sigma {sig:.3g})")  # fmt: skip
        ax.set_ylabel(_LABELS[c])
        ax.legend(fontsize=7, loc="best")
    axes[-1].set_xlabel("t [s]")
    horizon = "whole log" if val.segment is None else f"{val.segment:g}-s segments"
    fig.suptitle(f"held-out log {Path(val.log).name}: logged vs predicted ({horizon})", fontsize=9)
    fig.tight_layout()
    if path is None:
        return fig
    path = Path(path)
    atomic_write(path, lambda p: fig.savefig(p, dpi=110, format=path.suffix.lstrip(".") or "png"))
    plt.close(fig)
    return fig
