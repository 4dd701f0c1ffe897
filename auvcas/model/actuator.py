"""The stern-plane servo in the loop: first-order lag, rate limit, position limit and faults.

The paper's stern plane is instantaneous.  An :class:`Actuator` makes the fin angle
``delta`` a state of the closed loop driven by the law's command ``u``::

    delta' = clip((u_eff - delta) / tau, -r_max, r_max),   u_eff = clip(u, -limit, limit)

a first-order lag whose rate is saturated (a *saturated lag*: the rate limit is applied to
the lag's rate, so below the rate limit the response is exactly the lag).  A
:class:`Fault` switches at its start time ``t_f``:

- ``loe`` (loss of effectiveness): the fin produces the fraction ``value`` of its lift,
  i.e. the plant sees ``value * delta`` (lift is linear in the fin angle in the model);
- ``stuck``: ``delta' = 0`` after ``t_f``, the fin is held at its angle at ``t_f``;
- ``hardover``: the command is replaced by ``sign(value) * limit`` (driven to a limit at
  the servo's rate);
- ``bias``: the plant sees ``delta + value`` [rad] (a fin offset, e.g. a slipped linkage).

Every number enters the graph through :data:`ACTUATOR_LAYOUT` (appended to the plant
parameters), so one graph serves every actuator and fault.  The fault is active where the
symbolic flag ``active`` is 1; the backends set it so that the switch is exact (CVODES
restarts at ``t_f``; the fixed-step backends switch at the first step starting at or
after ``t_f``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import casadi as ca
import numpy as np

from auvcas.core._validate import finite_float, positive_float
from auvcas.core.layout import Layout

__all__ = [
    "ACTUATOR_LAYOUT",
    "DEFAULT_RATE_LIMIT",
    "DEFAULT_TAU",
    "Actuator",
    "Fault",
    "FaultKind",
    "fin_expressions",
    "parse_fault",
]

#: Servo time constant tau [s].  A typical value for a small-AUV fin servo
#: (assumed).  No fin-servo datasheet was found in the stored public material; the one public
#: REMUS 100 model found, Fossen's Python Vehicle Simulator (``remus100.py``,
#: ``T_delta = 1.0`` s "rudder/stern plane time constant", no rate limit), uses a slower
#: servo; ``--actuator-tau 1.0`` reproduces it (docs/sensor-noise.md, "Actuator").
DEFAULT_TAU = 0.1
#: Fin rate limit r_max [rad/s] (~29 deg/s).  A typical small-AUV value (assumed); see above.
DEFAULT_RATE_LIMIT = 0.5


class FaultKind(StrEnum):
    """Stern-plane fault kinds."""

    LOE = "loe"
    STUCK = "stuck"
    HARDOVER = "hardover"
    BIAS = "bias"


#: Default ``value`` of each fault kind: LOE keeps half the lift; hard-over to the + limit;
#: a bias of 0.05 rad (~3 deg); stuck has no value.
FAULT_DEFAULT_VALUE: dict[str, float] = {"loe": 0.5, "stuck": 0.0, "hardover": 1.0, "bias": 0.05}

#: Actuator parameters appended to the plant parameter vector: time constant [s], rate
#: limit [rad/s], position limit [rad], fault one-hot (loe, stuck, hardover, bias), fault
#: time [s] and value.
ACTUATOR_LAYOUT = Layout(
    "actuator",
    [
        ("tau", 1),
        ("rate_limit", 1),
        ("limit", 1),
        ("fault", 4),
        ("t_fault", 1),
        ("value", 1),
    ],
)

_KINDS = tuple(str(k) for k in FaultKind)


@dataclass(frozen=True, kw_only=True)
class Fault:
    """A stern-plane fault starting at ``time``.

    Parameters
    ----------
    kind : {"loe", "stuck", "hardover", "bias"}
    time : float
        Start time t_f [s], >= 0.
    value : float, optional
        ``loe``: remaining lift fraction in [0, 1] (default 0.5); ``hardover``: direction,
        sign of the limit (default +1); ``bias``: fin offset [rad] (default 0.05);
        ``stuck``: unused (0).
    """

    kind: str
    time: float
    value: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in _KINDS:
            raise ValueError(f"unknown fault kind {self.kind!r}; valid kinds: {', '.join(_KINDS)}")
        object.__setattr__(self, "kind", str(FaultKind(self.kind)))
        t = finite_float("fault time", self.time)
        if t < 0:
            raise ValueError(f"fault time must be >= 0 s, got {self.time!r}")
        object.__setattr__(self, "time", t)
        v = FAULT_DEFAULT_VALUE[self.kind] if self.value is None else self.value
        v = finite_float(f"{self.kind} fault value", v)
        if self.kind == FaultKind.LOE and not 0.0 <= v <= 1.0:
            raise ValueError(
                f"loe fault value (remaining lift fraction) must be in [0, 1], got {v!r}"
            )
        if self.kind == FaultKind.HARDOVER and v == 0.0:
            raise ValueError("hardover fault value (direction) must be nonzero, got 0")
        if self.kind == FaultKind.STUCK and v != 0.0:
            raise ValueError(f"stuck fault takes no value, got {v!r}")
        object.__setattr__(self, "value", v)


def parse_fault(text: str) -> Fault:
    """Parse ``KIND:T[:VALUE]`` (e.g. ``loe:100:0.3``, ``stuck:250``).

    Raises
    ------
    ValueError
        One line naming the bad text.
    """
    parts = str(text).strip().split(":")
    if len(parts) not in (2, 3):
        raise ValueError(f"fault must be KIND:T[:VALUE], got {text!r}")
    try:
        nums = [float(p) for p in parts[1:]]
    except ValueError:
        raise ValueError(f"fault time and value must be numbers, got {text!r}") from None
    return Fault(
        kind=parts[0].strip().lower(), time=nums[0], value=nums[1] if len(nums) == 2 else None
    )


@dataclass(frozen=True, kw_only=True)
class Actuator:
    """First-order stern-plane servo with a rate limit, a position limit and a fault.

    Parameters
    ----------
    tau : float
        Time constant [s], > 0 (default :data:`DEFAULT_TAU`).
    rate_limit : float
        Largest fin rate |delta'| [rad/s], > 0 (default :data:`DEFAULT_RATE_LIMIT`);
        ``math.inf`` for none.
    limit : float, optional
        Position limit [rad], > 0; default the simulated vehicle's stern limit.
    fault : Fault, optional
        One fault per run.
    """

    tau: float = DEFAULT_TAU
    rate_limit: float = DEFAULT_RATE_LIMIT
    limit: float | None = None
    fault: Fault | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "tau", positive_float("actuator tau", self.tau))
        r = float(self.rate_limit)
        if not r > 0 or math.isnan(r):
            raise ValueError(f"actuator rate limit must be > 0 rad/s, got {self.rate_limit!r}")
        object.__setattr__(self, "rate_limit", r)
        if self.limit is not None:
            object.__setattr__(self, "limit", positive_float("actuator limit", self.limit))
        if self.fault is not None and not isinstance(self.fault, Fault):
            raise ValueError(f"fault must be an auvcas.model.actuator.Fault, got {self.fault!r}")

    def parameters(self, stern_limit: float) -> np.ndarray:
        """The :data:`ACTUATOR_LAYOUT` vector (``limit`` defaults to ``stern_limit`` [rad]).

        An infinite rate limit is stored as 1e300 (the layout holds finite numbers).
        """
        onehot = np.zeros(4)
        t_f, value = 0.0, 0.0
        if self.fault is not None:
            onehot[_KINDS.index(self.fault.kind)] = 1.0
            t_f, value = self.fault.time, float(self.fault.value)
        return ACTUATOR_LAYOUT.pack(
            tau=self.tau,
            rate_limit=min(self.rate_limit, 1e300),
            limit=stern_limit if self.limit is None else self.limit,
            fault=onehot,
            t_fault=t_f,
            value=value,
        )


def fin_expressions(delta: Any, u: Any, pa: Any, active: Any) -> tuple[Any, Any]:
    """Fin rate and the fin angle the plant sees (symbolic).

    Parameters
    ----------
    delta : fin angle state [rad].
    u : the law's command [rad].
    pa : the :data:`ACTUATOR_LAYOUT` vector (symbolic).
    active : 1 where the fault is active, else 0.

    Returns
    -------
    (delta_dot [rad/s], delta_plant [rad])
    """
    a = ACTUATOR_LAYOUT.unpack(pa)
    loe, stuck, hard, bias = (a.fault[i] * active for i in range(4))
    lim = a.limit
    u_lim = ca.fmin(ca.fmax(u, -lim), lim)
    u_eff = (1 - hard) * u_lim + hard * ca.sign(a.value) * lim
    rate = ca.fmin(ca.fmax((u_eff - delta) / a.tau, -a.rate_limit), a.rate_limit)
    delta_dot = (1 - stuck) * rate
    eff = 1 - loe * (1 - a.value)
    delta_plant = eff * delta + bias * a.value
    return delta_dot, delta_plant
