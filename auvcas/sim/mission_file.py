"""Mission files (``--mission FILE.toml``): depth steps, speed profile, duration, dt, x0.

A ``[mission]`` table overrides parts of the paper's mission (steps to 2, 8 and 6 m at 0,
200 and 400 s from z = 0, constant surge speed, 600 s, dt = 0.01 s,
``x0 = (0.1, 0.1, 0.1, 0)``)::

    [mission]
    times = [0.0, 100.0]          # s, depth-step switching times
    depths = [5.0, 10.0]          # m, positive down
    speed = [[0.0, 1.5], [150.0, 2.0]]   # (t [s], U [m/s]) knots, piecewise linear
    duration = 300.0              # s
    dt = 0.01                     # s
    x0 = [0.0, 0.0, 0.0, 0.0]     # w [m/s], q [rad/s], theta [rad], z [m]

:func:`load_mission` returns a frozen :class:`Mission`; :func:`apply_mission` puts it in a
:class:`~auvcas.sim.scenarios.Scenario`.  Every problem is one ``ValueError`` line naming the
file and the field.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from auvcas.core._toml_values import kind, number, one_line, parse, read_text
from auvcas.core.names import DEFAULT_DT, MISSION_DURATION
from auvcas.model.speed import SpeedProfile
from auvcas.sim.scenarios import DepthCommand, Scenario

__all__ = [
    "MISSION_FIELDS",
    "Mission",
    "apply_mission",
    "load_mission",
    "loads_mission",
    "mission_from_mapping",
]

#: Keys of a ``[mission]`` table, with units.
MISSION_FIELDS: dict[str, str] = {
    "times": "s, depth-step switching times, strictly increasing",
    "depths": "m, commanded depth from each time on (positive down)",
    "z0": "m, depth the first step starts from",
    "speed": "knots [[t s, U m/s], ...] of the surge speed, piecewise linear",
    "duration": "s, mission length",
    "dt": "s, time step",
    "x0": "initial state [w m/s, q rad/s, theta rad, z m]",
}


@dataclass(frozen=True, kw_only=True)
class Mission:
    """A depth mission; the defaults are the paper's (docs/paper-reading.md).

    Attributes
    ----------
    times : tuple of float
        Depth-command switching times [s].
    depths : tuple of float
        Commanded depths [m, positive down], one per time.
    z0 : float
        Depth the first step starts from [m].
    speed : tuple of (t, U) or None
        Surge-speed knots (:class:`~auvcas.model.speed.SpeedProfile`); None keeps the
        scenario's speed.
    duration : float
        Mission length [s], > 0.
    dt : float
        Time step [s], ``0 < dt <= duration``.
    x0 : tuple of 4 floats
        Initial state ``(w [m/s], q [rad/s], theta [rad], z [m])``.
    realism : tuple of (key, value) or None
        The file's ``[realism]`` table, as given (control rate, servo, noise,
        fault); read by :func:`auvcas.sim.sampled.realism_from_mapping`.
    """

    times: tuple[float, ...] = (0.0, 200.0, 400.0)
    depths: tuple[float, ...] = (2.0, 8.0, 6.0)
    z0: float = 0.0
    speed: tuple[tuple[float, float], ...] | None = None
    duration: float = MISSION_DURATION
    dt: float = DEFAULT_DT
    x0: tuple[float, float, float, float] = (0.1, 0.1, 0.1, 0.0)
    realism: tuple[tuple[str, Any], ...] | None = None

    def __post_init__(self) -> None:
        sched = self.depth_steps  # validates times, depths, z0
        object.__setattr__(self, "times", sched.times)
        object.__setattr__(self, "depths", sched.depths)
        object.__setattr__(self, "z0", sched.z0)
        if self.speed is not None:
            object.__setattr__(self, "speed", SpeedProfile(tuple(self.speed)).knots)
        for name in ("duration", "dt"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"Mission.{name} must be a number, got {value!r}")
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"Mission.{name} must be finite and > 0 s, got {value!r}")
            object.__setattr__(self, name, float(value))
        if self.dt > self.duration:
            raise ValueError(
                f"Mission.dt ({self.dt:g} s) must not exceed duration ({self.duration:g} s)"
            )
        x0 = tuple(self.x0)
        if len(x0) != 4 or not all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in x0
        ):
            raise ValueError(f"Mission.x0 must be 4 finite numbers, got {self.x0!r}")
        object.__setattr__(self, "x0", tuple(float(v) for v in x0))

    @property
    def depth_steps(self) -> DepthCommand:
        """The depth command as a :class:`~auvcas.sim.scenarios.DepthCommand`."""
        if len(self.times) != len(self.depths):
            raise ValueError(
                f"Mission.depths has {len(self.depths)} entries but times has {len(self.times)}"
            )
        return DepthCommand(times=tuple(self.times), depths=tuple(self.depths), z0=self.z0)

    @property
    def profile(self) -> SpeedProfile | None:
        """The surge speed ``U(t)``, or None (keep the scenario's)."""
        return None if self.speed is None else SpeedProfile(self.speed)


def apply_mission(scenario: Scenario, mission: Mission) -> Scenario:
    """``scenario`` with the mission's depth command, speed profile, x0 and duration.

    ``dt`` is not part of a :class:`Scenario`: pass ``mission.dt`` to
    :func:`auvcas.sim.simulation`.
    """
    if not isinstance(mission, Mission):
        raise ValueError(f"mission must be an auvcas Mission, got {type(mission).__name__}")
    changes: dict[str, Any] = {
        "depth_steps": mission.depth_steps,
        "x0": mission.x0,
        "duration": mission.duration,
    }
    if mission.speed is not None:
        changes["speed"] = mission.profile
    return dataclasses.replace(scenario, **changes)


def _numbers(where: str, value: Any, n: int | None = None) -> tuple[float, ...]:
    if not isinstance(value, list):
        raise ValueError(f"{where} must be an array of numbers, got {kind(value)}")
    if n is not None and len(value) != n:
        raise ValueError(f"{where} must have {n} entries, got {len(value)}")
    return tuple(number(f"{where}[{i}]", v) for i, v in enumerate(value))


def mission_from_mapping(data: Mapping[str, Any], *, filename: str = "<mapping>") -> Mission:
    """The :class:`Mission` of a parsed file ``{"mission": {...}}`` (paper defaults elsewhere).

    Raises
    ------
    ValueError
        One line ``"<file>: mission.<field>: <what is wrong>"``.
    """
    if not isinstance(data, Mapping):
        raise ValueError(f"{filename}: expected a table with a [mission] section")
    extra = sorted(str(k) for k in data if k not in ("mission", "realism"))
    if extra:
        raise ValueError(
            f"{filename}: unknown top-level key(s) {extra}; expected [mission] (and [realism])"
        )
    if "mission" not in data:
        raise ValueError(f"{filename}: missing the [mission] table")
    table = data["mission"]
    if not isinstance(table, Mapping):
        raise ValueError(f"{filename}: mission must be a table, got {kind(table)}")
    kw: dict[str, Any] = {}
    for key, value in table.items():
        where = f"{filename}: mission.{key}"
        if key not in MISSION_FIELDS:
            near = difflib.get_close_matches(str(key), list(MISSION_FIELDS), n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise ValueError(f"{filename}: unknown field mission.{key!r}{hint}")
        if key in ("times", "depths"):
            kw[key] = _numbers(where, value)
            if not kw[key]:
                raise ValueError(f"{where} must not be empty")
        elif key == "x0":
            kw[key] = _numbers(where, value, 4)
        elif key == "speed":
            if not isinstance(value, list) or not value:
                raise ValueError(f"{where} must be a non-empty array of [t, U] knots")
            kw[key] = tuple(_numbers(f"{where}[{i}]", k, 2) for i, k in enumerate(value))
        else:
            kw[key] = number(where, value)
    if ("times" in kw) != ("depths" in kw):
        given, other = ("times", "depths") if "times" in kw else ("depths", "times")
        n_default = len(getattr(Mission(), other))
        if len(kw[given]) != n_default:
            raise ValueError(
                f"{filename}: mission.{given} has {len(kw[given])} entries; give mission."
                f"{other} too (the default has {n_default})"
            )
    if "realism" in data:  # its keys are checked by auvcas.sim.sampled
        if not isinstance(data["realism"], Mapping):
            raise ValueError(f"{filename}: realism must be a table, got {kind(data['realism'])}")
        kw["realism"] = tuple((str(k), v) for k, v in data["realism"].items())
    try:
        return Mission(**kw)
    except ValueError as exc:
        raise ValueError(f"{filename}: {one_line(exc)}") from None


def loads_mission(text: str, *, filename: str = "<string>") -> Mission:
    """The :class:`Mission` of TOML ``text``; one-line ``ValueError`` on any problem."""
    data = parse(text, filename)
    return mission_from_mapping(data, filename=filename)


def load_mission(path: str | Path) -> Mission:
    """The :class:`Mission` of the TOML file ``path``; one-line ``ValueError`` naming it."""
    return loads_mission(read_text(path, "mission"), filename=str(Path(path)))
