"""Sensor sets: which of ``(w, q, theta, z)`` a vehicle measures, with what noise and how often.

A real diving-plane autopilot reads depth from a pressure sensor and pitch and pitch rate
from an AHRS; heave velocity ``w`` comes, if at all, from a DVL.  A :class:`SensorSet` is
a tuple of :class:`SensorChannel` (``depth``, ``pitch``, ``pitch_rate``, ``heave``), each
with its white-noise sigma (default: the cited datasheet values of :data:`SIGMA_SOURCES`)
and its rate (default: every control sample).  :func:`parse_sensors` reads the CLI form
``depth,pitch,pitch_rate[,heave]``, each item optionally ``NAME=SIGMA`` and ``@HZ``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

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


@dataclass(frozen=True)
class SigmaSource:
    """Where one default measurement sigma comes from.

    Attributes
    ----------
    channel : str
        Measured quantity with its unit (``"q [rad/s]"``).
    sigma : float
        The white-noise standard deviation used, in the channel's unit.
    source : str
        Instrument, document and figure the value is taken from (or a plain statement that
        no datasheet figure was found).
    derivation : str
        How the figure becomes ``sigma`` (unit conversion, bandwidth).
    """

    channel: str
    sigma: float
    source: str
    derivation: str


#: MTi-300 gyroscope noise density [deg/s/sqrt(Hz)] and the band it is integrated over [Hz]
#: (the Nyquist band of a 10-Hz controller; an AHRS output filtered to that band).
_GYRO_DENSITY, _GYRO_BAND = 0.01, 5.0
#: Bar30 (MS5837-30BA) pressure resolution [mbar] and seawater density [kg/m^3].
_BAR30_RES_MBAR, _RHO_SEA, _G = 0.2, 1025.0, 9.81

#: The default sigmas of ``(w, q, theta, z)`` with their sources (public datasheets and
#: papers; docs/sensor-noise.md gives the addresses).
SIGMA_SOURCES: tuple[SigmaSource, ...] = (
    SigmaSource(
        "w [m/s]",
        0.01,
        "no DVL manufacturer figure found: the Teledyne RDI Pathfinder DVL Guide (P/N "
        "95B-6116-00, April 2018, p. 88) describes the single-ping statistical uncertainty "
        "without a number in the stored pages; the value is that of a public DVL simulator "
        "(RWTH Aachen IRT dvl_simulator, beam_velocity_noise_std = 0.01 m/s)",
        "used as is (beam noise taken as heave-velocity noise; a simulator value, not a datasheet)",
    ),
    SigmaSource(
        "q [rad/s]",
        math.radians(_GYRO_DENSITY * math.sqrt(_GYRO_BAND)),
        "Xsens/Movella MTi-300 AHRS datasheet (May 2023), gyroscope noise density "
        f"{_GYRO_DENSITY:g} deg/s/sqrt(Hz)",
        f"{_GYRO_DENSITY:g} deg/s/sqrt(Hz) x sqrt({_GYRO_BAND:g} Hz) = "
        f"{_GYRO_DENSITY * math.sqrt(_GYRO_BAND):.4g} deg/s, in rad/s",
    ),
    SigmaSource(
        "theta [rad]",
        math.radians(0.2),
        "Xsens/Movella MTi-300 AHRS datasheet (May 2023), sensor-fusion roll/pitch 0.2 deg RMS",
        "0.2 deg in rad; an RMS accuracy used as white noise (conservative: part of it is "
        "slowly varying)",
    ),
    SigmaSource(
        "z [m]",
        _BAR30_RES_MBAR * 100.0 / (_RHO_SEA * _G),
        "Blue Robotics Bar30 depth sensor (Measurement Specialties MS5837-30BA), README of "
        f"bluerobotics/bar30-pressure-sensor: resolution {_BAR30_RES_MBAR:g} mbar (printed "
        "'0.2 bar', a slip: it adds '2mm in the water column'), 2 mm of water column",
        f"{_BAR30_RES_MBAR:g} mbar / (rho g), rho = {_RHO_SEA:g} kg/m^3, g = {_G:g} m/s^2 "
        "(its absolute accuracy, +-50 mbar on 0-6 bar, is a bias, not noise)",
    ),
)

#: Default white-noise standard deviations of the measurement ``(w, q, theta, z)``
#: ``(m/s, rad/s, rad, m)``: heave velocity 0.01 m/s, pitch rate 3.9e-4 rad/s, pitch
#: 3.5e-3 rad, depth 2.0e-3 m.  Each value and its source is in :data:`SIGMA_SOURCES`
#: (printed by :meth:`Sensors.describe`); the heave-velocity value is a simulator's, no
#: DVL datasheet figure was found.
DEFAULT_SIGMA: tuple[float, float, float, float] = tuple(s.sigma for s in SIGMA_SOURCES)  # type: ignore[assignment]


#: Channel name -> index in the state ``(w, q, theta, z)``.  ``heave`` is a DVL's heave
#: velocity, ``pitch`` and ``pitch_rate`` an AHRS's, ``depth`` a pressure sensor's.
CHANNELS: dict[str, int] = {"heave": 0, "pitch_rate": 1, "pitch": 2, "depth": 3}


@dataclass(frozen=True)
class SensorChannel:
    """One measured channel.

    Attributes
    ----------
    name : str
        A key of :data:`CHANNELS`.
    sigma : float
        White-noise standard deviation per sample, > 0, in the state's unit (m/s, rad/s,
        rad, m).  Default: :data:`DEFAULT_SIGMA`'s value for the channel.
    rate : float or None
        Measurement rate [Hz]; None: every control sample.  The control rate must be a
        whole multiple of it (:meth:`SensorSet.every`).
    """

    name: str
    sigma: float
    rate: float | None = None

    def __post_init__(self) -> None:
        if self.name not in CHANNELS:
            raise ValueError(f"unknown sensor {self.name!r}; valid: {', '.join(CHANNELS)}")
        s = float(self.sigma)
        if not (math.isfinite(s) and s > 0):
            raise ValueError(f"sensor {self.name} sigma must be finite and > 0, got {self.sigma!r}")
        object.__setattr__(self, "sigma", s)
        if self.rate is not None:
            r = float(self.rate)
            if not (math.isfinite(r) and r > 0):
                raise ValueError(
                    f"sensor {self.name} rate must be finite and > 0, got {self.rate!r}"
                )
            object.__setattr__(self, "rate", r)

    @property
    def index(self) -> int:
        """Index of the measured state in ``(w, q, theta, z)``."""
        return CHANNELS[self.name]


@dataclass(frozen=True)
class SensorSet:
    """The measured channels of a vehicle, in the order given (no channel twice).

    Attributes
    ----------
    channels : tuple of SensorChannel
    """

    channels: tuple[SensorChannel, ...]

    def __post_init__(self) -> None:
        chans = tuple(self.channels)
        if not chans:
            raise ValueError("a sensor set needs at least one channel")
        names = [c.name for c in chans]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"sensor {dup[0]!r} given twice")
        object.__setattr__(self, "channels", chans)

    @property
    def names(self) -> tuple[str, ...]:
        """Channel names in order."""
        return tuple(c.name for c in self.channels)

    @property
    def C(self) -> np.ndarray:
        """Measurement matrix of ``(w, q, theta, z)``, shape ``(n_y, 4)``: ``y = C x + v``."""
        C = np.zeros((len(self.channels), 4))
        for i, c in enumerate(self.channels):
            C[i, c.index] = 1.0
        return C

    @property
    def R(self) -> np.ndarray:
        """Measurement-noise covariance ``diag(sigma^2)``, shape ``(n_y, n_y)``."""
        return np.diag([c.sigma**2 for c in self.channels])

    def every(self, control_rate: float) -> np.ndarray:
        """Samples between two measurements of each channel at ``control_rate`` [Hz].

        Raises
        ------
        ValueError
            A channel whose rate exceeds the control rate or does not divide it.
        """
        out = []
        for c in self.channels:
            if c.rate is None:
                out.append(1)
                continue
            n = round(control_rate / c.rate)
            if n < 1 or abs(n * c.rate - control_rate) > 1e-9 * control_rate:
                raise ValueError(
                    f"sensor {c.name} at {c.rate:g} Hz cannot run at the control rate "
                    f"{control_rate:g} Hz (it must be the control rate divided by a whole number)"
                )
            out.append(n)
        return np.array(out, dtype=int)

    def describe(self) -> str:
        """``depth (sigma 0.00199 m), ...`` for reports."""
        units = {"heave": "m/s", "pitch_rate": "rad/s", "pitch": "rad", "depth": "m"}
        parts = []
        for c in self.channels:
            rate = "" if c.rate is None else f" at {c.rate:g} Hz"
            parts.append(f"{c.name} (sigma {c.sigma:.3g} {units[c.name]}{rate})")
        return ", ".join(parts)


def _default_channel(name: str) -> SensorChannel:
    if name not in CHANNELS:
        raise ValueError(f"unknown sensor {name!r}; valid: {', '.join(CHANNELS)}")
    return SensorChannel(name, DEFAULT_SIGMA[CHANNELS[name]])


#: The default set: depth, pitch and pitch rate (no DVL), at the cited default sigmas.
DEFAULT_SENSORS = SensorSet(tuple(_default_channel(n) for n in ("depth", "pitch", "pitch_rate")))


def parse_sensors(text: str) -> SensorSet:
    """Parse ``NAME[=SIGMA][@HZ],...`` into a :class:`SensorSet`.

    Parameters
    ----------
    text : str
        Comma-separated channels of :data:`CHANNELS`, e.g. ``"depth,pitch,pitch_rate"``;
        ``depth=0.005`` sets a sigma (state unit), ``depth@5`` a rate [Hz].

    Raises
    ------
    ValueError
        One line naming the bad item: an unknown sensor, a sigma or rate that is not a
        finite number > 0, an empty list, a sensor given twice.

    Examples
    --------
    >>> parse_sensors("depth,pitch=0.01@5").names
    ('depth', 'pitch')
    """
    items = [s.strip() for s in str(text).split(",")]
    if not any(items):
        raise ValueError(f"empty sensor list {text!r}; valid sensors: {', '.join(CHANNELS)}")
    chans = []
    for item in items:
        if not item:
            raise ValueError(f"empty item in sensor list {text!r}")
        head, _, rate_s = item.partition("@")
        name, eq, sigma_s = head.partition("=")
        base = _default_channel(name.strip())
        sigma, rate = base.sigma, None
        try:
            if eq:
                sigma = float(sigma_s)
            if rate_s or "@" in item:
                rate = float(rate_s)
        except ValueError:
            raise ValueError(f"sensor item {item!r}: sigma and rate must be numbers") from None
        chans.append(SensorChannel(base.name, sigma, rate))
    return SensorSet(tuple(chans))
