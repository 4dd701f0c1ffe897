"""How the guidance sets the pace: settling time against theta_I and K_z per controller.

The paper's settling times spread over 37-69 s; ours all land near 60 s.  The depth loop's
time constant is ``1 / (U theta_I K_z)`` (Eq. 15 linearised), so the guidance, not the
inner loop, sets the settling time.  :func:`settling_sensitivity` measures it over a grid of
the two guidance parameters for each controller, so a reader can see whether any guidance
setting reproduces the paper's numbers.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvcas.control.foftsmc import FOFTSMC
from auvcas.control.guidance import Guidance
from auvcas.control.hinf import HinfController
from auvcas.core.errors import SimulationError
from auvcas.sim.metrics import run_status
from auvcas.sim.scenarios import Scenario, resolve_gain
from auvcas.sim.simulation import simulate

__all__ = ["SensitivityRow", "settling_sensitivity", "sensitivity_markdown"]

#: Default grid: theta_I [rad] and K_z [1/m] (the defaults are 0.1 and 0.4).
THETA_I_GRID = (0.05, 0.1, 0.2, 0.3)
K_Z_GRID = (0.2, 0.4, 0.8)


@dataclass(frozen=True)
class SensitivityRow:
    """Worst-step settling time [s] (None: not settled or lost) of one setting."""

    controller: str
    theta_I: float
    K_z: float
    settling_s: float | None
    per_step_s: tuple[float | None, ...]
    status: str


def settling_sensitivity(
    sc: Scenario,
    *,
    theta_I: Sequence[float] = THETA_I_GRID,
    K_z: Sequence[float] = K_Z_GRID,
    controllers: Sequence[str] = ("hinf", "foftsmc"),
    backend: str = "c",
) -> list[SensitivityRow]:
    """Settling time of ``sc``'s mission for every (theta_I, K_z) and controller.

    The H-inf gain is the scenario's (designed once; the design does not depend on the
    guidance parameters).
    """
    rows = []
    K = resolve_gain(sc)
    for name in controllers:
        for ti in theta_I:
            for kz in K_z:
                run = dataclasses.replace(sc, guidance=Guidance(theta_I=ti, K_z=kz))
                ctrl: Any = HinfController(K) if name == "hinf" else FOFTSMC()
                try:
                    status, _, m = run_status(simulate(run, ctrl, backend=backend))
                except SimulationError:
                    rows.append(SensitivityRow(name, ti, kz, None, (), "diverged"))
                    continue
                steps = () if m is None else tuple(s.settling_time_s for s in m.steps)
                worst = None if m is None else m.worst_settling_time_s
                rows.append(SensitivityRow(name, ti, kz, worst, steps, str(status)))
    return rows


def sensitivity_markdown(rows: Sequence[SensitivityRow]) -> str:
    """One table per controller: rows theta_I, columns K_z, cells worst-step settling [s]."""
    out = []
    for name in dict.fromkeys(r.controller for r in rows):
        sub = [r for r in rows if r.controller == name]
        kzs = sorted({r.K_z for r in sub})
        tis = sorted({r.theta_I for r in sub})
        cell = {(r.theta_I, r.K_z): r for r in sub}
        out.append(f"{name}: worst-step settling time [s] (2 % band)\n")
        out.append("| theta_I [rad] / K_z [1/m] | " + " | ".join(f"{k:g}" for k in kzs) + " |")
        out.append("|---|" + "---|" * len(kzs))
        for ti in tis:
            vals = []
            for k in kzs:
                r = cell[(ti, k)]
                vals.append("-" if r.settling_s is None else f"{r.settling_s:.1f}")
            out.append(f"| {ti:g} | " + " | ".join(vals) + " |")
        out.append("")
    return "\n".join(out)


def plot_sensitivity(rows: Sequence[SensitivityRow], paper_range: tuple[float, float]) -> Any:
    """Settling time against theta_I, one line per K_z and controller; the paper's range
    shaded."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5), layout="constrained")
    ax.axhspan(*paper_range, color="0.9", label="paper's Table 2 range")
    styles = {"hinf": "-o", "foftsmc": "--s"}
    for name in dict.fromkeys(r.controller for r in rows):
        for j, kz in enumerate(sorted({r.K_z for r in rows})):
            sub = sorted((r for r in rows if r.controller == name and r.K_z == kz),
                         key=lambda r: r.theta_I)  # fmt: skip
            y = [np.nan if r.settling_s is None else r.settling_s for r in sub]
            ax.plot([r.theta_I for r in sub], y, styles.get(name, "-"), color=f"C{j}",
                    label=f"{name}, K_z = {kz:g} 1/m")  # fmt: skip
    ax.set_xlabel("theta_I [rad]")
    ax.set_ylabel("worst-step settling time [s]")
    ax.set_title("The guidance sets the pace (perturbed scenario)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return fig
