"""Effort-weight trade-off study: what rho in ``z = [C x; rho u]`` costs and buys.

:func:`effort_sweep` designs the scenario gains (:func:`auvcas.design.policy.design`) over a grid of
effort weights rho and records, per (rho, scenario): alpha and its split into the dynamic
part and the feedthrough floor, ``||K||_2`` against the bound and the gain-bound LMI margin
(is the bound active?), the robustness of the running loop ``A + B K T`` (largest real part
of its eigenvalues; gain and phase margin of the loop broken at the stern-plane input, by
python-control) and, optionally, the nonlinear mission (``auvcas.sim.simulation``, rk4 backend):
peak stern angle, worst 2 % settling time, time spent at the stern limit.  This is the study
behind :data:`auvcas.design.options.DEFAULT_EFFORT_WEIGHT`; ``auvcas design --sweep
effort-weight=LO:HI:N`` runs it from the command line.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from auvcas.core import _io
from auvcas.core.errors import SynthesisError
from auvcas.core.names import DEFAULT_SURGE
from auvcas.design.options import DEFAULT_EFFORT_WEIGHT, LMIOptions
from auvcas.design.policy import SCENARIOS, design
from auvcas.model.dynamics import DivingPlaneModel
from auvcas.model.vehicle import paper_vehicle
from auvcas.sim.metrics import mission_metrics
from auvcas.sim.plotting import save_figure
from auvcas.sim.scenarios import scenario
from auvcas.sim.simulation import simulate

__all__ = ["EffortRow", "EffortSweep", "effort_sweep", "input_margins", "parse_sweep"]

#: Saturated time counts samples with ``|delta| >= stern_limit - SAT_TOL`` [rad].
SAT_TOL = 1e-9


@dataclass(frozen=True)
class EffortRow:
    """One design of the sweep (None fields: not computed or the design failed).

    Attributes
    ----------
    effort_weight : float
        rho.
    scenario : str
        Paper scenario.
    status : str
        ``"optimal"`` or the :class:`~auvcas.core.errors.SynthesisError` status.
    K : list of float or None
        Gain of ``u = K e`` [rad per state unit].
    alpha : float or None
        Certified bound of the design.
    hinf_dynamic, feedthrough_norm : float or None
        alpha's dynamic part ``||C_z (sI - A_cl)^-1 B_w||_inf`` and the feedthrough floor
        ``||D_zw||``.
    gain_norm : float or None
        ``||K||_2``.
    gain_ratio : float or None
        ``||K||_2 / max_gain``.
    gain_bound_margin : float or None
        Smallest margin of the two gain-bound LMI blocks (about eps = 1e-7 when the bound
        is active).
    max_real_eig : float or None
        Largest real part of the eigenvalues of the running loop ``A + B K T`` [1/s].
    gain_margin_db, phase_margin_deg : float or None
        Margins of ``L(s) = -K T (sI - A)^-1 B`` (loop broken at the input); ``inf``
        gain margin when the phase never crosses -180 deg.
    peak_delta_deg, settling_time_s, saturated_time_s : float or None
        Mission (with ``simulate=True``): peak ``|delta|`` [deg], worst 2 % settling
        time [s] (None if a step did not settle), time at the stern limit [s].
    error : str or None
        Message of a failed design.
    """

    effort_weight: float
    scenario: str
    status: str
    K: list[float] | None = None
    alpha: float | None = None
    hinf_dynamic: float | None = None
    feedthrough_norm: float | None = None
    gain_norm: float | None = None
    gain_ratio: float | None = None
    gain_bound_margin: float | None = None
    max_real_eig: float | None = None
    gain_margin_db: float | None = None
    phase_margin_deg: float | None = None
    peak_delta_deg: float | None = None
    settling_time_s: float | None = None
    saturated_time_s: float | None = None
    error: str | None = None

    @property
    def bound_inactive(self) -> bool:
        """``||K|| <= 0.8 max_gain`` and a gain-bound margin >= 1e-5 (100 x eps)."""
        return (
            self.gain_ratio is not None
            and self.gain_ratio <= 0.8
            and self.gain_bound_margin is not None
            and self.gain_bound_margin >= 1e-5
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of the fields plus ``bound_inactive``."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__}
        out["bound_inactive"] = self.bound_inactive
        return out


@dataclass(frozen=True)
class EffortSweep:
    """Result of :func:`effort_sweep`."""

    surge: float
    weights: tuple[float, ...]
    rows: tuple[EffortRow, ...]
    default: float = DEFAULT_EFFORT_WEIGHT
    options: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON of ``tradeoff.json``."""
        return {
            "surge": self.surge,
            "effort_weights": list(self.weights),
            "default_effort_weight": self.default,
            "options": dict(self.options),
            "rows": [r.to_dict() for r in self.rows],
        }

    def table(self) -> str:
        """Plain-text table, one line per (rho, scenario); ``*`` marks the default rho."""
        head = (
            f"{'rho':>7} {'scenario':9} {'alpha':>9} {'dyn':>9} {'feedthr':>8} {'|K|':>7} "
            f"{'|K|/max':>7} {'gb.marg':>8} {'maxRe':>7} {'GM dB':>6} {'PM deg':>6} "
            f"{'peak deg':>8} {'settle s':>8} {'sat s':>6}"
        )
        lines = [head]

        def f(v: float | None, fmt: str, width: int) -> str:
            if v is None:
                return " " * (width - 1) + "-"
            if isinstance(v, float) and math.isinf(v):
                return f"{'inf':>{width}}"
            return format(v, fmt).rjust(width)

        for r in self.rows:
            mark = "*" if math.isclose(r.effort_weight, self.default) else " "
            if r.status != "optimal":
                lines.append(f"{r.effort_weight:6.4g}{mark} {r.scenario:9} {r.status}")
                continue
            lines.append(
                f"{r.effort_weight:6.4g}{mark} {r.scenario:9} {f(r.alpha, '.5f', 9)} "
                f"{f(r.hinf_dynamic, '.5f', 9)} {f(r.feedthrough_norm, '.4f', 8)} "
                f"{f(r.gain_norm, '.3f', 7)} {f(r.gain_ratio, '.3f', 7)} "
                f"{f(r.gain_bound_margin, '.1e', 8)} {f(r.max_real_eig, '.3f', 7)} "
                f"{f(r.gain_margin_db, '.1f', 6)} {f(r.phase_margin_deg, '.1f', 6)} "
                f"{f(r.peak_delta_deg, '.2f', 8)} {f(r.settling_time_s, '.1f', 8)} "
                f"{f(r.saturated_time_s, '.2f', 6)}"
            )
        return "\n".join(lines)

    def plot(self) -> Any:
        """Figure against rho: alpha, ``||K||/max_gain``, max Re eig, saturated time.

        The last panel shows the phase margin instead when the sweep ran no missions.
        """
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
        panels = [
            ("alpha", "alpha [-]"),
            ("gain_ratio", "||K||_2 / max_gain [-]"),
            ("max_real_eig", "max Re eig(A + B K T) [1/s]"),
            ("saturated_time_s", "time at the stern limit [s]")
            if any(r.saturated_time_s is not None for r in self.rows)
            else ("phase_margin_deg", "phase margin at the input [deg]"),
        ]
        for ax, (key, label) in zip(axes.ravel(), panels, strict=True):
            for scen in dict.fromkeys(r.scenario for r in self.rows):
                pts = [
                    (r.effort_weight, getattr(r, key))
                    for r in self.rows
                    if r.scenario == scen and getattr(r, key) is not None
                ]
                if pts:
                    x, y = zip(*pts, strict=True)
                    ax.plot(x, y, marker="o", ms=3, label=scen)
            ax.axvline(self.default, color="k", ls="--", lw=0.8)
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
        axes[0, 0].set_yscale("log")
        axes[0, 1].axhline(0.8, color="r", ls=":", lw=0.8)
        for ax in axes[1]:
            ax.set_xlabel("effort weight rho [-]")
        axes[0, 0].legend()
        fig.suptitle(f"Effort-weight trade-off at U = {self.surge:g} m/s (dashed: default rho)")
        fig.tight_layout()
        return fig

    def write(self, out_dir: str | Path) -> list[Path]:
        """Write ``tradeoff.json`` and ``tradeoff.png`` atomically into ``out_dir``."""

        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        paths = [_io.atomic_write_text(out / "tradeoff.json", _io.dumps(self.to_dict()) + "\n")]
        paths.append(save_figure(self.plot(), out / "tradeoff.png", close=True))
        return paths


def input_margins(A: Any, B: Any, K: Any, T: Any = None) -> tuple[float, float]:
    """Gain margin [dB] and phase margin [deg] of the loop broken at the input.

    ``L(s) = -K T (sI - A)^-1 B`` (``u = K T x`` is negative feedback of ``-K T``), by
    :func:`control.stability_margins`; ``inf`` when there is no crossing.
    """
    import control

    KT = np.atleast_2d(K) if T is None else np.atleast_2d(K) @ np.asarray(T, dtype=float)
    L = control.ss(np.asarray(A, float), np.asarray(B, float), -KT, np.zeros((1, 1)))
    gm, pm, *_ = control.stability_margins(L)
    gm_db = math.inf if not np.isfinite(gm) or gm <= 0 else 20 * math.log10(gm)
    pm_deg = math.inf if not np.isfinite(pm) else float(pm)
    return gm_db, pm_deg


def _mission(case: str, K: np.ndarray) -> tuple[float, float | None, float]:

    sc = scenario(case, gain=np.asarray(K, dtype=float).reshape(3))
    res = simulate(sc, backend="rk4")
    delta = np.asarray(res.delta, dtype=float)
    t = np.asarray(res.t, dtype=float)
    dt = np.diff(t, append=t[-1])
    sat = float(np.sum(dt[np.abs(delta) >= sc.vehicle.stern_limit - SAT_TOL]))
    mm = mission_metrics(res)
    return float(np.degrees(np.max(np.abs(delta)))), mm.worst_settling_time_s, sat


def effort_sweep(
    weights: Sequence[float],
    *,
    scenarios: Sequence[str] = SCENARIOS,
    surge: float = DEFAULT_SURGE,
    vehicle: Any = None,
    simulate: bool = False,
    options: LMIOptions | None = None,
) -> EffortSweep:
    """Design every scenario at every effort weight and collect the trade-off.

    Parameters
    ----------
    weights : sequence of float
        Effort weights rho >= 0 (at least one).
    scenarios : sequence of str
        Paper scenarios (default all three).
    surge : float
        Surge speed U [m/s] of the design plant (Jacobian at the origin).
    vehicle : Vehicle, optional
        Default :func:`auvcas.paper_vehicle`.
    simulate : bool
        Also run each gain through the paper mission (rk4 backend, ~0.5 s per run) for the
        peak stern angle, settling time and saturated time.
    options : LMIOptions, optional
        The LMI options of every design, with ``effort_weight`` replaced by each weight;
        None: each scenario's defaults (``LMIOptions.for_scenario``).

    Returns
    -------
    EffortSweep

    Raises
    ------
    ValueError
        No weights, a negative / non-finite weight, unknown scenario.
    """

    ws = [float(w) for w in weights]
    if not ws:
        raise ValueError("weights must contain at least one effort weight")
    for w in ws:
        if not (math.isfinite(w) and w >= 0):
            raise ValueError(f"effort weights must be finite and >= 0, got {w!r}")
    if simulate and vehicle is not None:
        raise ValueError("simulate=True runs the paper scenarios, i.e. the paper vehicle")
    plant = DivingPlaneModel(paper_vehicle() if vehicle is None else vehicle).linearize(surge=surge)
    if options is not None and not isinstance(options, LMIOptions):
        raise TypeError(f"options must be an LMIOptions, got {type(options).__name__}")

    def base(case: str) -> LMIOptions:
        return LMIOptions.for_scenario(case) if options is None else options

    rows: list[EffortRow] = []
    for w in ws:
        for name in scenarios:
            try:
                res = design(name, plant, dataclasses.replace(base(name), effort_weight=w))
            except SynthesisError as exc:
                rows.append(EffortRow(w, name, exc.status, error=str(exc)))
                continue
            cert = res.certificate
            T = res.T
            mg = res.max_gain
            gb = [v for k, v in cert.lmi_margins.items() if k.startswith("gain bound")]
            gm_db, pm_deg = input_margins(plant.A, plant.B, res.K, T)
            peak = settle = sat = None
            if simulate:
                peak, settle, sat = _mission(name, res.K)
            loop = "A + B K T" if "A + B K T" in cert.loops else "A + B K"
            rows.append(
                EffortRow(
                    effort_weight=w,
                    scenario=name,
                    status=res.status,
                    K=[float(k) for k in np.ravel(res.K)],
                    alpha=res.alpha,
                    hinf_dynamic=cert.hinf_dynamic,
                    feedthrough_norm=cert.feedthrough_norm,
                    gain_norm=cert.gain_norm,
                    gain_ratio=None if mg is None else cert.gain_norm / mg,
                    gain_bound_margin=min(gb) if gb else None,
                    max_real_eig=cert.loops[loop].max_real_part,
                    gain_margin_db=gm_db,
                    phase_margin_deg=pm_deg,
                    peak_delta_deg=peak,
                    settling_time_s=settle,
                    saturated_time_s=sat,
                )
            )
    opts = base(scenarios[0]).to_dict()
    opts.pop("effort_weight")  # swept
    return EffortSweep(surge=float(surge), weights=tuple(ws), rows=tuple(rows), options=opts)


#: Most effort weights of one sweep (each is three LMI solves).
MAX_SWEEP = 64


def parse_sweep(text: str) -> np.ndarray:
    """``"effort-weight=LO:HI:N"`` -> ``numpy.linspace(LO, HI, N)``.

    Raises
    ------
    ValueError
        Another parameter name, or LO, HI, N that are not finite, ``0 <= LO <= HI``,
        integer ``1 <= N <= MAX_SWEEP`` (``N = 1`` needs ``LO == HI``); checked before
        anything is allocated.
    """
    if len(text) > 200:
        raise ValueError(f"expected effort-weight=LO:HI:N, got {len(text)} characters")
    name, sep, spec = text.partition("=")
    if not sep or name.strip() != "effort-weight":
        raise ValueError(f"expected effort-weight=LO:HI:N, got {text!r}")
    parts = spec.split(":")
    try:
        lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
        if len(parts) != 3:
            raise IndexError
    except (ValueError, IndexError):
        raise ValueError(f"expected effort-weight=LO:HI:N, got {text!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo <= hi and n >= 1):
        raise ValueError(f"need finite 0 <= LO <= HI and N >= 1, got {text!r}")
    if n > MAX_SWEEP:
        raise ValueError(f"at most N = {MAX_SWEEP} effort weights, got {n}")
    if n == 1 and lo != hi:
        raise ValueError(f"N = 1 needs LO == HI, got {text!r}")
    return np.linspace(lo, hi, n)
