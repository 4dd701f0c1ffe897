"""Synthetic logs: a simulated trajectory sampled at a sensor rate, with seeded sensor noise.

``auvcas simulate --out DIR`` writes ``DIR/trajectory.csv`` (``t,w,q,theta,z,delta,z_ref,
theta_d,U``, SI, every ``dt``).  :func:`log_from_trajectory` keeps every row on the sensor
grid ``t0 + k / rate``, keeps the chosen channels, and adds white noise drawn by
:class:`auvcas.sim.sampled.Sensors` (the cited :data:`~auvcas.sim.sampled.DEFAULT_SIGMA` unless
given), so users can rehearse identification on data whose truth they know.  The stern
angle and the surge speed are inputs and stay exact: the model treats ``delta`` as held
from each sample to the next, which is exact for an open-loop stern profile with knots on
the sensor grid and for a sampled-data controller running at the sensor rate.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from auvcas.identify.log import OUTPUTS, FlightLog, default_sigma
from auvcas.sim.sampled import Sensors

__all__ = ["log_from_arrays", "log_from_result", "log_from_trajectory", "read_trajectory"]

_TRAJECTORY_COLUMNS = ("t", "w", "q", "theta", "z", "delta", "z_ref", "theta_d", "U")


def read_trajectory(path: str | Path) -> dict[str, np.ndarray]:
    """The columns of a ``trajectory.csv`` (or of ``DIR/trajectory.csv``), SI.

    Raises
    ------
    ValueError
        One line naming the file: not found, or not a trajectory of ``auvcas simulate``.
    """
    path = Path(path)
    if path.is_dir():
        path = path / "trajectory.csv"
    if not path.is_file():
        raise ValueError(f"{path}: trajectory file not found (auvcas simulate --out DIR)")
    with path.open(encoding="utf-8") as fh:
        header = fh.readline().strip().split(",")
    missing = [c for c in ("t", "w", "q", "theta", "z", "delta", "U") if c not in header]
    if missing:
        raise ValueError(
            f"{path}: not a trajectory of auvcas simulate (missing column(s) {missing}; "
            f"expected {','.join(_TRAJECTORY_COLUMNS)})"
        )
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as exc:
        raise ValueError(
            f"{path}: cannot read the trajectory ({' '.join(str(exc).split())})"
        ) from None
    if not np.all(np.isfinite(data)):
        row = int(np.flatnonzero(~np.all(np.isfinite(data), axis=1))[0]) + 1
        raise ValueError(f"{path}: row {row}: non-finite value in the trajectory")
    return {c: data[:, j] for j, c in enumerate(header)}


def log_from_arrays(
    columns: dict[str, np.ndarray],
    *,
    rate: float = 10.0,
    channels: tuple[str, ...] = OUTPUTS,
    sigma: dict[str, float] | None = None,
    seed: int = 0,
    name: str = "<synthetic>",
) -> FlightLog:
    """A noisy log sampled at ``rate`` Hz from the trajectory ``columns``.

    Parameters
    ----------
    columns : dict of str to array
        A trajectory, SI (:func:`read_trajectory`).
    rate : float
        Sensor rate [Hz]; its period must be a whole multiple of the trajectory's step.
    channels : tuple of str
        Measured channels kept, among :data:`~auvcas.identify.log.OUTPUTS`.
    sigma : dict of str to float, optional
        Noise standard deviation per channel, SI (0 for none); default the cited
        :data:`~auvcas.sim.sampled.DEFAULT_SIGMA`.
    seed : int
        Seed of the noise (:class:`auvcas.sim.sampled.Sensors`).
    name : str
        Name of the log in messages.

    Returns
    -------
    FlightLog
        With ``sigma`` the noise used (a noise-free channel keeps the default sigma as its
        weight, marked ``"default"``).
    """
    sigma = dict(sigma or {})
    bad = [c for c in channels if c not in OUTPUTS] + [c for c in sigma if c not in OUTPUTS]
    if bad:
        raise ValueError(f"unknown channel {bad[0]!r}; channels: {', '.join(OUTPUTS)}")
    if not rate > 0:
        raise ValueError(f"sensor rate must be > 0 Hz, got {rate!r}")
    t = np.asarray(columns["t"], dtype=float)
    dt = float(np.median(np.diff(t)))
    stride = round(1.0 / (rate * dt))
    if stride < 1 or abs(stride * dt * rate - 1.0) > 1e-6:
        raise ValueError(
            f"sensor period 1/{rate:g} Hz is not a whole multiple of the trajectory step {dt:g} s"
        )
    idx = np.arange(0, t.size, stride)
    noise_sigma = tuple(float(sigma.get(c, default_sigma(c))) for c in OUTPUTS)
    errors = Sensors(sigma=noise_sigma, seed=seed).table(idx.size)
    outputs = {
        c: np.asarray(columns[c], dtype=float)[idx] + errors[:, OUTPUTS.index(c)] for c in channels
    }
    weights = {c: noise_sigma[OUTPUTS.index(c)] or default_sigma(c) for c in channels}
    source = {c: "noise" if noise_sigma[OUTPUTS.index(c)] > 0 else "default" for c in channels}
    return FlightLog(
        t=t[idx],
        delta=np.asarray(columns["delta"], dtype=float)[idx],
        U=np.asarray(columns["U"], dtype=float)[idx],
        outputs=outputs,
        sigma=weights,
        name=name,
        sigma_source=source,
    )


def log_from_trajectory(path: str | Path, **options) -> FlightLog:
    """:func:`log_from_arrays` of the trajectory at ``path`` (a file or ``DIR``)."""
    return log_from_arrays(read_trajectory(path), name=str(path), **options)


def log_from_result(result, **options) -> FlightLog:
    """:func:`log_from_arrays` of a :class:`auvcas.sim.simulation.SimulationResult`."""
    x = np.asarray(result.x)
    columns = {"t": result.t, "w": x[:, 0], "q": x[:, 1], "theta": x[:, 2], "z": x[:, 3],
               "delta": result.delta, "U": result.U}  # fmt: skip
    return log_from_arrays(columns, **options)
