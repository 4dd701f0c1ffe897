"""The options of the LMI syntheses (Theorems 2-4) as one validated frozen value.

:class:`LMIOptions` holds every knob of :func:`~auvcas.design.lmi.synthesize_nominal`,
:func:`~auvcas.design.lmi.synthesize_perturbed` and :func:`~auvcas.design.lmi.synthesize_uncertain`
(and, through them, of :func:`~auvcas.design.policy.design`, the gain schedules, the surge
sweep and the trade-off study).  Its defaults are the LMIs as the paper prints them: no gain
bound, no decay rate, ``z = C x``, alpha minimised.  :meth:`LMIOptions.for_scenario` gives
the defaults the design policy applies to a paper scenario (:data:`SCENARIO_DEFAULTS`);
variants are made with :func:`dataclasses.replace`, which validates again.

Every numeric field is checked against a stated finite range (:data:`OPTION_RANGES`) when
the value is built, so a bad value is refused before any solver is set up; the ranges keep
every product the problem set-up forms (e.g. ``(max_gain s)^2`` with the input scale ``s``)
finite in double precision.  A value inside its range can still give a problem the solver
cannot solve; the :class:`~auvcas.core.errors.SynthesisError` then names the option that most
likely caused it.
"""

from __future__ import annotations

import dataclasses
import math
import operator
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Literal

from auvcas.core.names import SCENARIO_NAMES

__all__ = [
    "DEFAULT_ALPHA_SLACK",
    "DEFAULT_EFFORT_WEIGHT",
    "DEFAULT_EPS",
    "OPTION_RANGES",
    "SCENARIO_DEFAULTS",
    "LMIOptionError",
    "LMIOptions",
    "Objective",
    "Solver",
]

Solver = Literal["CLARABEL", "SCS"]
Objective = Literal["min_alpha", "feasibility"]

#: Solvers :class:`LMIOptions` accepts (cvxpy names).
SOLVERS: tuple[str, ...] = ("CLARABEL", "SCS")

#: Objectives :class:`LMIOptions` accepts.
OBJECTIVES: tuple[str, ...] = ("min_alpha", "feasibility")

#: Default margin for strict inequalities: ``X >= eps I``, ``LMI <= -eps I``, ``alpha >= eps``.
DEFAULT_EPS = 1e-7

#: Default effort weight rho of ``z = [C x; rho u]`` of the design policy (chosen by the
#: trade-off study, :mod:`auvcas.studies.tradeoff`; docs/paper-reading.md).
DEFAULT_EFFORT_WEIGHT = 1.0

#: Default centring slack of the design policy: alpha within 5 % of its minimum.
DEFAULT_ALPHA_SLACK = 0.05

#: Closed range ``(low, high)`` allowed for each numeric field of :class:`LMIOptions`.
#: ``max_gain``, ``decay_rate`` and ``alpha_slack`` may also be None (constraint or centring
#: dropped); ``alpha`` is None unless ``objective="feasibility"``.  The upper ends keep the
#: set-up finite (``(max_gain s)^2`` stays below 1e300 for any input scale ``s < 1e138``); a
#: problem inside the ranges can still be too badly conditioned to solve (the synthesis
#: error then names the option).
OPTION_RANGES: Mapping[str, tuple[float, float]] = MappingProxyType(
    {
        "max_gain": (1e-12, 1e12),
        "decay_rate": (0.0, 1e3),
        "eps": (1e-12, 1e-2),
        "alpha": (1e-12, 1e12),
        "effort_weight": (0.0, 1e4),
        "alpha_slack": (1e-9, 10.0),
        "n_delta": (0, 100_000),
    }
)

#: Defaults the design policy (:func:`auvcas.design.policy.design`) applies per paper
#: scenario: a gain bound of 20, decay rate 0.1 1/s, effort weight 1 and 5 % centring slack
#: (the reasons are in :mod:`auvcas.design.policy`).  :meth:`LMIOptions.for_scenario` builds
#: the options from them.
SCENARIO_DEFAULTS: dict[str, dict[str, float]] = {
    case: {
        "max_gain": 20.0,
        "decay_rate": 0.1,
        "effort_weight": DEFAULT_EFFORT_WEIGHT,
        "alpha_slack": DEFAULT_ALPHA_SLACK,
    }
    for case in SCENARIO_NAMES
}


class LMIOptionError(ValueError):
    """An :class:`LMIOptions` field has a value outside its allowed range or set.

    Attributes
    ----------
    field : str
        The field's name (e.g. ``"max_gain"``).
    value : object
        The value given.
    """

    def __init__(self, message: str, *, field: str, value: object):
        super().__init__(message)
        self.field = field
        self.value = value


def _in_range(name: str, value: object, what: str, *, optional: bool = False) -> float | None:
    """``value`` as a float inside ``OPTION_RANGES[name]`` (None passes when ``optional``)."""
    if value is None and optional:
        return None
    lo, hi = OPTION_RANGES[name]
    none = " or None" if optional else ""
    msg = f"{name} ({what}) must be a number in [{lo:g}, {hi:g}]{none}, got {value!r}"
    if isinstance(value, bool):
        raise LMIOptionError(msg, field=name, value=value)
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise LMIOptionError(msg, field=name, value=value) from None
    if not (math.isfinite(out) and lo <= out <= hi):
        raise LMIOptionError(msg, field=name, value=value)
    return out


@dataclass(frozen=True, kw_only=True)
class LMIOptions:
    """Options of the LMI syntheses (Theorems 3 and 4; ``eps`` and ``solver`` also Theorem 2).

    The defaults are the LMIs as printed (no gain bound, no decay rate, ``z = C x``,
    minimise alpha); :meth:`for_scenario` gives the design policy's defaults.  Every field is
    validated when the value is built (:data:`OPTION_RANGES`); a bad value raises
    :class:`LMIOptionError` (a ``ValueError``) naming the field, the value and the range.

    Attributes
    ----------
    max_gain : float or None
        Guaranteed bound on ``||K||_2`` [rad per state unit], in ``[1e-12, 1e12]``; None: no
        bound.  Not in the paper: a scalar ``lam > 0`` with ``X >= lam I`` and
        ``[[max_gain^2 lam I, W], [W^T, X]] >= 0`` gives ``||K||_2 <= max_gain`` next to
        Eq. 21 / 24.  Without it, minimising alpha drives ``||K||`` to very large values.  Default
        None.
    decay_rate : float or None
        Decay rate r [1/s], in ``[0, 1e3]``; None: not imposed.  Adds ``2 r X`` to the
        (1, 1) block of Eq. 21 / 24, so the certified loop's poles lie left of ``-r``.
        Default None.
    eps : float
        Margin eps [-] of the strict inequalities of Eq. 18 / 21 / 24, in ``[1e-12, 1e-2]``:
        ``X >= eps I``, ``LMI <= -eps I``, ``alpha >= eps`` (and ``beta >= eps``).  Default
        1e-7 (:data:`DEFAULT_EPS`).
    solver : {"CLARABEL", "SCS"}
        cvxpy solver: ``"CLARABEL"`` (interior point, default) or ``"SCS"`` (first-order, a
        less accurate fallback; a larger ``eps`` such as 1e-6 helps it).  Default "CLARABEL".
    objective : {"min_alpha", "feasibility"}
        ``"min_alpha"``: minimise alpha, the bound of Eq. 20 / 22; ``"feasibility"``: any
        feasible point of Eq. 21 / 24 at the given ``alpha`` with no objective (the paper's
        YALMIP way).  Default "min_alpha".
    alpha : float or None
        The H-infinity bound alpha [-] of Eq. 20 / 22 (the ``-alpha I`` blocks of Eq. 21 /
        24), in ``[1e-12, 1e12]``; required with ``objective="feasibility"``, None
        otherwise.  Default None.
    effort_weight : float
        Effort weight rho [-] (u and C x are both angles [rad]), in ``[0, 1e4]``:
        performance output ``z = [C x; rho u]``, which enters Eq. 21 / 24 as
        ``C_z X + D_zu W`` in place of ``C X``; 0 is the paper's ``z = C x``.  Default 0.0.
    alpha_slack : float or None
        Centring slack [-], in ``[1e-9, 10]``, with ``objective="min_alpha"`` only: after
        minimising alpha of Eq. 21 / 24 (``alpha_min``), return the point of a feasibility
        solve at ``alpha = (1 + alpha_slack) alpha_min``.  None: the minimiser itself.
        Default None.
    n_delta : int
        Number of random ``||Delta||_2 <= 1`` (besides the sign vertices and Delta = 0) on
        which the certificate re-checks Theorem 4's bound (Eq. 24), an integer in
        ``[0, 100000]``; unused by Theorem 3.  Default 24.

    Examples
    --------
    >>> import dataclasses
    >>> opts = LMIOptions.for_scenario("perturbed")
    >>> opts.max_gain, opts.decay_rate, opts.effort_weight, opts.alpha_slack
    (20.0, 0.1, 1.0, 0.05)
    >>> dataclasses.replace(opts, max_gain=40.0).max_gain
    40.0
    >>> try:
    ...     LMIOptions(max_gain=1e200)
    ... except ValueError as exc:
    ...     print(exc)
    max_gain (bound on ||K||_2) must be a number in [1e-12, 1e+12] or None, got 1e+200
    """

    max_gain: float | None = None
    decay_rate: float | None = None
    eps: float = DEFAULT_EPS
    solver: Solver = "CLARABEL"
    objective: Objective = "min_alpha"
    alpha: float | None = None
    effort_weight: float = 0.0
    alpha_slack: float | None = None
    n_delta: int = 24

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(
            self,
            "max_gain",
            _in_range("max_gain", self.max_gain, "bound on ||K||_2", optional=True),
        )
        set_(
            self,
            "decay_rate",
            _in_range("decay_rate", self.decay_rate, "decay rate [1/s]", optional=True),
        )
        set_(self, "eps", _in_range("eps", self.eps, "LMI margin"))
        solver = str(self.solver).upper() if isinstance(self.solver, str) else self.solver
        if solver not in SOLVERS:
            raise LMIOptionError(
                f"solver must be one of {list(SOLVERS)}, got {self.solver!r}",
                field="solver",
                value=self.solver,
            )
        set_(self, "solver", solver)
        if self.objective not in OBJECTIVES:
            raise LMIOptionError(
                f"objective must be one of {list(OBJECTIVES)}, got {self.objective!r}",
                field="objective",
                value=self.objective,
            )
        if self.objective == "feasibility":
            if self.alpha is None:
                raise LMIOptionError(
                    "alpha must be given when objective='feasibility'", field="alpha", value=None
                )
            set_(self, "alpha", _in_range("alpha", self.alpha, "H-infinity bound"))
        elif self.alpha is not None:
            raise LMIOptionError(
                "alpha is only used with objective='feasibility'", field="alpha", value=self.alpha
            )
        set_(
            self,
            "effort_weight",
            _in_range("effort_weight", self.effort_weight, "rho of z = [C x; rho u]"),
        )
        if self.alpha_slack is not None:
            set_(self, "alpha_slack", _in_range("alpha_slack", self.alpha_slack, "centring slack"))
            if self.objective != "min_alpha":
                raise LMIOptionError(
                    "alpha_slack is only used with objective='min_alpha'",
                    field="alpha_slack",
                    value=self.alpha_slack,
                )
        lo, hi = OPTION_RANGES["n_delta"]
        try:
            n_delta = None if isinstance(self.n_delta, bool) else operator.index(self.n_delta)
        except TypeError:
            n_delta = None
        if n_delta is None or not lo <= n_delta <= hi:
            raise LMIOptionError(
                f"n_delta (sampled uncertainties) must be an integer in [{lo}, {hi}], "
                f"got {self.n_delta!r}",
                field="n_delta",
                value=self.n_delta,
            )
        set_(self, "n_delta", int(n_delta))

    @classmethod
    def for_scenario(cls, case: str, **changes: Any) -> LMIOptions:
        """The design policy's options for a paper scenario, with ``changes`` applied.

        Starts from :data:`SCENARIO_DEFAULTS` ``[case]``; with ``objective="feasibility"``
        in ``changes`` the centring slack is dropped (it belongs to the minimisation) unless
        ``changes`` sets it.

        Parameters
        ----------
        case : {"nominal", "perturbed", "uncertain"}
            Paper scenario.
        **changes
            Field values replacing the defaults (e.g. ``max_gain=None`` drops the bound).

        Raises
        ------
        ValueError
            Unknown scenario, unknown field or a bad value (:class:`LMIOptionError`).
        """
        if case not in SCENARIO_DEFAULTS:
            raise ValueError(f"scenario must be one of {list(SCENARIO_DEFAULTS)}, got {case!r}")
        unknown = sorted(set(changes) - {f.name for f in dataclasses.fields(cls)})
        if unknown:
            raise ValueError(f"unknown LMI option(s) {unknown}")
        values: dict[str, Any] = dict(SCENARIO_DEFAULTS[case])
        if changes.get("objective", "min_alpha") != "min_alpha":
            values.pop("alpha_slack")
        values.update(changes)
        return cls(**values)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of the fields."""
        return dataclasses.asdict(self)
