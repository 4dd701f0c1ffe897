"""Flight logs for identification: a CSV of ``t`` plus measured channels, an optional TOML sidecar.

A log is a CSV file with a header line naming ``t`` and any of :data:`CHANNELS`
(``z, theta, q, w, delta, U``); the inputs ``delta`` and ``U`` are required, the measured
outputs ``z, theta, q, w`` are each optional.  A sidecar ``NAME.toml`` next to ``NAME.csv``
may give the unit of each column and the sensor sigma of each output::

    [units]
    theta = "deg"     # rad (default) or deg
    q = "deg/s"       # rad/s (default) or deg/s
    [sigma]           # white-noise standard deviation, in the column's unit
    theta = 0.2
    z = 0.002

Without a sidecar every column is SI (s, m, rad, rad/s, m/s) and the sigma of each output is
the cited default of :data:`auvcas.sim.sampled.DEFAULT_SIGMA` (its sources in
:data:`auvcas.sim.sampled.SIGMA_SOURCES`).  :func:`load_log` / :func:`parse_log` return a
:class:`FlightLog` in SI; every problem is one ``ValueError`` line naming the file, the row
(1-based data row, the header is row 0) and the column.
"""

from __future__ import annotations

import csv
import difflib
import io
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from auvcas.core._toml_values import kind, number, parse, read_text, short
from auvcas.sim.sampled import DEFAULT_SIGMA

__all__ = [
    "CHANNELS",
    "INPUTS",
    "MIN_ROWS",
    "OUTPUTS",
    "UNITS",
    "FlightLog",
    "default_sigma",
    "dumps_log",
    "load_log",
    "parse_log",
]

#: Measured outputs, in the model's state order ``x = (w, q, theta, z)``.
OUTPUTS: tuple[str, ...] = ("w", "q", "theta", "z")
#: Inputs the model needs at every sample: stern angle [rad] and surge speed [m/s].
INPUTS: tuple[str, ...] = ("delta", "U")
#: Every column a log may hold besides ``t``.
CHANNELS: tuple[str, ...] = ("z", "theta", "q", "w", "delta", "U")
#: Fewest data rows of a log (the fit needs more residuals than unknowns per interval).
MIN_ROWS = 10

#: Accepted units per column and the factor to SI.
UNITS: dict[str, dict[str, float]] = {
    "t": {"s": 1.0},
    "z": {"m": 1.0},
    "w": {"m/s": 1.0},
    "U": {"m/s": 1.0},
    "theta": {"rad": 1.0, "deg": math.pi / 180.0},
    "delta": {"rad": 1.0, "deg": math.pi / 180.0},
    "q": {"rad/s": 1.0, "deg/s": math.pi / 180.0},
}
_SI = {name: next(iter(units)) for name, units in UNITS.items()}


def default_sigma(channel: str) -> float:
    """The cited default sensor sigma of an output channel, SI (:data:`DEFAULT_SIGMA`)."""
    return float(DEFAULT_SIGMA[OUTPUTS.index(channel)])


@dataclass(frozen=True)
class FlightLog:
    """One manoeuvre's log in SI units.

    Attributes
    ----------
    t : numpy.ndarray, shape (N,)
        Sample times [s], strictly increasing.
    delta, U : numpy.ndarray, shape (N,)
        Stern angle [rad] (held from each sample to the next) and surge speed [m/s].
    outputs : dict of str to numpy.ndarray
        Measured channels among :data:`OUTPUTS` (``z`` [m], ``theta`` [rad], ``q``
        [rad/s], ``w`` [m/s]), each shape (N,).
    sigma : dict of str to float
        Sensor standard deviation of each measured channel, SI, > 0.
    name : str
        Where the log came from (file name), used in messages.
    sigma_source : dict of str to str
        ``"sidecar"`` or ``"default"`` per channel.
    """

    t: np.ndarray
    delta: np.ndarray
    U: np.ndarray
    outputs: dict[str, np.ndarray]
    sigma: dict[str, float]
    name: str = "<log>"
    sigma_source: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = np.asarray(self.t).size
        for key in ("t", "delta", "U"):
            arr = np.array(getattr(self, key), dtype=float).ravel()
            if arr.size != n:
                raise ValueError(f"{self.name}: column {key} has {arr.size} rows, t has {n}")
            arr.setflags(write=False)
            object.__setattr__(self, key, arr)
        outs = {}
        for key in OUTPUTS:
            if key in self.outputs:
                arr = np.array(self.outputs[key], dtype=float).ravel()
                if arr.size != n:
                    raise ValueError(f"{self.name}: column {key} has {arr.size} rows, t has {n}")
                arr.setflags(write=False)
                outs[key] = arr
        extra = set(self.outputs) - set(OUTPUTS)
        if extra:
            raise ValueError(f"{self.name}: unknown output channel(s) {sorted(extra)}")
        if not outs:
            raise ValueError(f"{self.name}: no measured channel (give any of {', '.join(OUTPUTS)})")
        object.__setattr__(self, "outputs", outs)
        sig = {}
        for key in outs:
            s = float(self.sigma.get(key, default_sigma(key)))
            if not (math.isfinite(s) and s > 0):
                raise ValueError(f"{self.name}: sigma of {key} must be finite and > 0, got {s!r}")
            sig[key] = s
        object.__setattr__(self, "sigma", sig)
        src = {k: self.sigma_source.get(k, "given") for k in outs}
        object.__setattr__(self, "sigma_source", src)

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.t.size)

    @property
    def duration(self) -> float:
        """``t[-1] - t[0]`` [s]."""
        return float(self.t[-1] - self.t[0])

    @property
    def channels(self) -> tuple[str, ...]:
        """Measured channels, in state order."""
        return tuple(k for k in OUTPUTS if k in self.outputs)


def _row_error(name: str, row: int, column: str, what: str) -> ValueError:
    return ValueError(f"{name}: row {row}, column {column}: {what}")


def _sidecar(data: dict[str, Any], name: str, header: list[str]) -> tuple[dict, dict]:
    extra = sorted(str(k) for k in data if k not in ("units", "sigma"))
    if extra:
        raise ValueError(f"{name}: unknown sidecar table(s) {extra}; expected [units], [sigma]")
    units: dict[str, float] = {}
    unit_names: dict[str, str] = {}
    table = data.get("units", {})
    if not isinstance(table, dict):
        raise ValueError(f"{name}: units must be a table, got {kind(table)}")
    for col, unit in table.items():
        if col not in UNITS:
            raise ValueError(f"{name}: units.{col}: unknown column (columns: t, "
                             f"{', '.join(CHANNELS)})")  # fmt: skip
        if col not in header:
            raise ValueError(f"{name}: units.{col}: the CSV has no column {col}")
        if not isinstance(unit, str) or unit not in UNITS[col]:
            raise ValueError(
                f"{name}: units.{col} = {short(unit)} does not match column {col} "
                f"(accepted: {', '.join(UNITS[col])})"
            )
        units[col] = UNITS[col][unit]
        unit_names[col] = unit
    sigma: dict[str, float] = {}
    table = data.get("sigma", {})
    if not isinstance(table, dict):
        raise ValueError(f"{name}: sigma must be a table, got {kind(table)}")
    for col, value in table.items():
        if col not in OUTPUTS:
            raise ValueError(f"{name}: sigma.{col}: not a measured channel ({', '.join(OUTPUTS)})")
        if col not in header:
            raise ValueError(f"{name}: sigma.{col}: the CSV has no column {col}")
        s = number(f"{name}: sigma.{col}", value)
        if not s > 0:
            raise ValueError(f"{name}: sigma.{col} must be > 0 {unit_names.get(col, _SI[col])}")
        sigma[col] = s * units.get(col, 1.0)
    return units, sigma


def parse_log(
    text: str, *, sidecar: str | None = None, name: str = "<log>", min_rows: int = MIN_ROWS
) -> FlightLog:
    """Parse the CSV ``text`` of a log (and the TOML ``sidecar`` text, if any) into SI.

    Parameters
    ----------
    text : str
        CSV with a header line: ``t`` and any of :data:`CHANNELS`, each once.
    sidecar : str, optional
        TOML text with ``[units]`` and ``[sigma]`` tables (module docstring).
    name : str
        File name used in messages.
    min_rows : int
        Fewest data rows accepted.

    Returns
    -------
    FlightLog

    Raises
    ------
    ValueError
        One line ``"<name>: row R, column C: <what>"`` for a bad cell (not a number, NaN or
        infinite, time not strictly increasing), or naming the header problem (missing
        ``t``, ``delta`` or ``U``, no measured channel, unknown or repeated column), a unit
        that does not match its column, a non-positive sigma, or too few rows.
    """
    if not isinstance(text, str):
        raise ValueError(f"{name}: expected CSV text, got {type(text).__name__}")
    rows = list(csv.reader(io.StringIO(text)))
    while rows and not any(c.strip() for c in rows[-1]):
        rows.pop()
    if not rows:
        raise ValueError(f"{name}: empty log (expected a header line t,z,theta,...,delta,U)")
    header = [c.strip() for c in rows[0]]
    valid = ("t", *CHANNELS)
    for j, col in enumerate(header):
        if col not in valid:
            near = difflib.get_close_matches(col, valid, n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise ValueError(
                f"{name}: row 0, column {j + 1}: unknown column {short(col)}{hint}; a log has "
                f"t and any of {', '.join(CHANNELS)}"
            )
        if header.index(col) != j:
            raise ValueError(f"{name}: row 0, column {j + 1}: column {col} appears twice")
    for col in ("t", *INPUTS):
        if col not in header:
            what = {"t": "time t [s]", "delta": "stern angle delta", "U": "surge speed U"}[col]
            raise ValueError(f"{name}: row 0: missing column {col} ({what} is required)")
    if not any(c in header for c in OUTPUTS):
        raise ValueError(f"{name}: row 0: no measured channel; give any of {', '.join(OUTPUTS)}")
    units, sigma = ({}, {})
    if sidecar is not None:
        units, sigma = _sidecar(parse(sidecar, f"{name} sidecar"), f"{name} sidecar", header)
    data = rows[1:]
    if len(data) < min_rows:
        raise ValueError(
            f"{name}: row {len(data)}: log too short ({len(data)} rows, at least {min_rows})"
        )
    values = np.empty((len(data), len(header)))
    for i, row in enumerate(data, start=1):
        if len(row) != len(header):
            raise ValueError(f"{name}: row {i}: {len(row)} fields, the header has {len(header)}")
        for j, cell in enumerate(row):
            try:
                v = float(cell)
            except ValueError:
                raise _row_error(
                    name, i, header[j], f"not a number: {short(cell.strip())}"
                ) from None
            if not math.isfinite(v):
                raise _row_error(name, i, header[j], f"{cell.strip()} is not a finite number")
            values[i - 1, j] = v
    cols = {col: values[:, j] * units.get(col, 1.0) for j, col in enumerate(header)}
    t = cols["t"]
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        i = int(bad[0]) + 2
        raise _row_error(
            name, i, "t", f"time must increase strictly, got {t[i - 1]:.9g} s after "
            f"{t[i - 2]:.9g} s"
        )  # fmt: skip
    bad = np.flatnonzero(cols["U"] <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise _row_error(name, i, "U", f"surge speed must be > 0 m/s, got {cols['U'][i - 1]!r}")
    outputs = {c: cols[c] for c in OUTPUTS if c in cols}
    return FlightLog(
        t=t,
        delta=cols["delta"],
        U=cols["U"],
        outputs=outputs,
        sigma={c: sigma.get(c, default_sigma(c)) for c in outputs},
        name=name,
        sigma_source={c: "sidecar" if c in sigma else "default" for c in outputs},
    )


def load_log(path: str | Path, *, min_rows: int = MIN_ROWS) -> FlightLog:
    """The log of CSV file ``path`` with its sidecar ``path.with_suffix('.toml')`` if present.

    Raises
    ------
    ValueError
        One line naming the file (see :func:`parse_log`).
    """
    path = Path(path)
    side = path.with_suffix(".toml")
    side_text = read_text(side, "log sidecar") if side.is_file() else None
    return parse_log(read_text(path, "log"), sidecar=side_text, name=str(path), min_rows=min_rows)


def dumps_log(log: FlightLog) -> tuple[str, str]:
    """The CSV text (SI, full precision) and the sidecar TOML text of ``log``.

    :func:`parse_log` of the pair gives back ``log`` (same numbers, same sigmas).
    """
    cols = ["t", *[c for c in CHANNELS if c in log.outputs or c in INPUTS]]
    arrays = {"t": log.t, "delta": log.delta, "U": log.U, **log.outputs}
    lines = [",".join(cols)]
    data = np.column_stack([arrays[c] for c in cols])
    lines += [",".join(f"{v:.17g}" for v in row) for row in data]
    side = ["# sensor sigma per channel (SI units: m, rad, rad/s, m/s)", "[sigma]"]
    side += [f"{c} = {log.sigma[c]!r}" for c in OUTPUTS if c in log.outputs]
    return "\n".join(lines) + "\n", "\n".join(side) + "\n"
