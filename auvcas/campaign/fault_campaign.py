"""Mission success under random stern-plane faults, per controller (sampled-data, Python).

Each run draws, from its own seed (:func:`~auvcas.campaign.draws.run_seeds`), the
campaign's vehicle coefficients, signals and initial state (:class:`DrawLaw`) and then the
fault (:class:`FaultLaw`): the kind (``kinds``, equal odds), the start time
``U[time_range]`` and the size (loss of effectiveness: remaining lift ``U[lambda_range]``;
hard-over: side +-1 with equal odds; stuck: none), and the sensor-noise seed.  Every
controller flies the same draws.

A run is a **success** when the depth is tracked within ``bound`` (default 0.5 m) at every
sample outside the transients (the first ``transient`` seconds after each depth-command
step), or when it was **safely aborted**: ``hinf-ftc`` commanded the emergency ascent and
the vehicle surfaced within the mission.  The batched C engine has no detector, so these
runs use the Python sampled-data loop (:func:`auvcas.sim.sampled.simulate_realistic` with
the C plant), 10 Hz ZOH, the default servo and sensor noise.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvcas.campaign.draws import DrawLaw, drawn_scenario, run_seeds
from auvcas.control.hinf import HinfController
from auvcas.faults.detector import DetectorSettings
from auvcas.faults.ftc import simulate_ftc
from auvcas.model.actuator import Actuator, Fault
from auvcas.sim.closed_loop import DivergenceError
from auvcas.sim.controllers import make_controller
from auvcas.sim.sampled import Realism, Sensors, simulate_realistic
from auvcas.sim.scenarios import Scenario

__all__ = [
    "CAMPAIGN_CONTROLLERS",
    "DEFAULT_BOUND",
    "DEFAULT_TRANSIENT",
    "FaultLaw",
    "fault_campaign",
    "tracked",
]

#: Controllers of a fault campaign.
CAMPAIGN_CONTROLLERS = ("hinf", "hinf-reliable", "hinf-ftc", "foftsmc", "pid")
#: Depth-error bound of a tracked mission [m].
DEFAULT_BOUND = 0.5
#: Seconds after each depth-command step that are not judged (the step's transient).
DEFAULT_TRANSIENT = 100.0


@dataclass(frozen=True)
class FaultLaw:
    """The distribution of one run's fault (module docstring).

    Attributes
    ----------
    kinds : tuple of str
        Fault kinds drawn with equal odds.
    time_range : (float, float)
        Start time [s].
    lambda_range : (float, float)
        Remaining lift fraction of a loss of effectiveness.
    """

    kinds: tuple[str, ...] = ("loe", "stuck", "hardover")
    time_range: tuple[float, float] = (50.0, 550.0)
    lambda_range: tuple[float, float] = (0.3, 1.0)

    def draw(self, rng: np.random.Generator) -> Fault:
        """One fault."""
        kind = self.kinds[int(rng.integers(len(self.kinds)))]
        t = float(rng.uniform(*self.time_range))
        lam = float(rng.uniform(*self.lambda_range))
        side = float(rng.choice([-1.0, 1.0]))
        value = {"loe": lam, "stuck": None, "hardover": side}.get(kind)
        return Fault(kind=kind, time=t, value=value)


def tracked(res: Any, sc: Scenario, bound: float, transient: float) -> tuple[bool, float]:
    """Whether ``|z - z_ref| <= bound`` outside the step transients, and the worst error [m]."""
    t = np.asarray(res.t)
    judged = np.ones(t.size, dtype=bool)
    for step in sc.depth_steps.steps(sc.duration):
        judged &= ~((t >= step.start) & (t < step.start + transient))
    err = np.abs(np.asarray(res.x)[:, 3] - np.asarray(res.z_ref))
    worst = float(np.max(err[judged])) if judged.any() else 0.0
    return worst <= bound, worst


@dataclass(frozen=True)
class FaultCampaign:
    """Per-run outcomes of a fault campaign.

    Attributes
    ----------
    records : list of dict
        One per (run, controller): fault, outcome, success, worst error.
    controllers : tuple of str
    runs : int
    settings : dict
        Law, bound, transient, seed, vehicle, speed.
    """

    records: list[dict[str, Any]]
    controllers: tuple[str, ...]
    runs: int
    settings: dict[str, Any] = field(default_factory=dict)

    def success_rates(self) -> dict[str, float]:
        """Fraction of successful runs per controller."""
        out = {}
        for c in self.controllers:
            rs = [r for r in self.records if r["controller"] == c]
            out[c] = sum(r["success"] for r in rs) / len(rs) if rs else float("nan")
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {
            "settings": dict(self.settings),
            "runs": self.runs,
            "success_rate": self.success_rates(),
            "records": list(self.records),
        }


def fault_campaign(
    base: Scenario,
    *,
    runs: int,
    seed: int,
    reliable_gain: Any,
    detector: DetectorSettings,
    controllers: tuple[str, ...] = CAMPAIGN_CONTROLLERS,
    law: FaultLaw | None = None,
    draw_law: DrawLaw | None = None,
    bound: float = DEFAULT_BOUND,
    transient: float = DEFAULT_TRANSIENT,
    control_rate: float = 10.0,
    progress: Any = None,
) -> FaultCampaign:
    """Fly ``runs`` seeded faulty missions with each controller (module docstring)."""
    law = FaultLaw() if law is None else law
    draw_law = DrawLaw() if draw_law is None else draw_law
    bad = sorted(set(controllers) - set(CAMPAIGN_CONTROLLERS))
    if bad:
        raise ValueError(f"unknown controllers {bad}; valid: {list(CAMPAIGN_CONTROLLERS)}")
    records = []
    for i, s in enumerate(run_seeds(seed, runs)):
        rng = np.random.default_rng(int(s))
        values = dict(zip(_draw_names(), draw_law.draw(rng), strict=True))
        fault = law.draw(rng)
        noise_seed = int(rng.integers(2**31))
        sc = drawn_scenario(base, values)
        realism = Realism(
            control_rate=control_rate, actuator=Actuator(fault=fault),
            sensors=Sensors(seed=noise_seed),
        )  # fmt: skip
        for c in controllers:
            rec = {"run": i, "controller": c, "fault": fault.kind, "fault_time": fault.time,
                   "fault_value": fault.value}  # fmt: skip
            try:
                if c == "hinf-ftc":
                    out = simulate_ftc(sc, realism, detector, reliable_gain, backend="c")
                    ok, worst = tracked(out.result, sc, bound, transient)
                    aborted_safely = out.t_abort is not None and out.t_surfaced is not None
                    rec.update(outcome=out.outcome, t_switch=out.t_switch, t_abort=out.t_abort)
                    ok = aborted_safely or (out.t_abort is None and ok)
                else:
                    ctrl = _controller(c, sc, reliable_gain)
                    res = simulate_realistic(sc, ctrl, realism, backend="c")
                    ok, worst = tracked(res, sc, bound, transient)
                    rec["outcome"] = "tracked" if ok else "lost depth"
                rec.update(success=bool(ok), worst_error=worst)
            except DivergenceError as exc:
                rec.update(success=False, worst_error=float("inf"), outcome=f"diverged: {exc}")
            records.append(rec)
        if progress is not None:
            progress(i + 1, runs)
    return FaultCampaign(
        records=records,
        controllers=tuple(controllers),
        runs=runs,
        settings={
            "vehicle": base.vehicle.name, "surge": base.surge, "scenario": base.name,
            "seed": seed, "bound_m": bound, "transient_s": transient,
            "fault_law": {"kinds": list(law.kinds), "time_range": list(law.time_range),
                          "lambda_range": list(law.lambda_range)},
            "spread": draw_law.spread, "control_rate": control_rate,
        },
    )  # fmt: skip


def _draw_names() -> tuple[str, ...]:
    from auvcas.campaign.draws import DRAW_NAMES

    return DRAW_NAMES


def _controller(name: str, sc: Scenario, reliable_gain: Any):
    if name == "hinf-reliable":
        return HinfController(np.asarray(reliable_gain, dtype=float).reshape(3))
    return make_controller(name, sc)
