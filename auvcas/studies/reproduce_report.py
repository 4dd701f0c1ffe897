"""The report of the paper's study (``auvcas reproduce``): tables, figures, markdown, JSON.

Formats a :class:`~auvcas.studies.reproduce.Reproduction` (what
:func:`~auvcas.studies.reproduce.run_reproduction` computed) as ``table2.csv``,
``table2.md``, ``report.md``, ``results.json`` and PNG figures, and writes them into one
folder as one set, every file atomically (:func:`write_outputs`).
"""

from __future__ import annotations

import csv
import dataclasses
import io
import os
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from auvcas.control.hinf import HinfController as _H
from auvcas.core import _io
from auvcas.design.policy import guidance_transform
from auvcas.sim.closed_loop import build_closed_loop
from auvcas.sim.metrics import MAX_DEPTH_ERROR_M, MAX_PITCH_RAD
from auvcas.sim.plotting import plot_comparison, plot_side_by_side, save_figure
from auvcas.sim.scenarios import scenario as _scenario
from auvcas.studies.paper_audit import format_values
from auvcas.studies.reproduce import (
    PAPER_WAY,
    PLAIN,
    SCENARIOS,
    Reproduction,
)
from auvcas.studies.sensitivity import plot_sensitivity, sensitivity_markdown

__all__ = [
    "TABLE_COLUMNS",
    "prepare_output_dir",
    "report_markdown",
    "results_dict",
    "table_csv",
    "table_markdown",
    "table_rows",
    "write_figures",
    "write_outputs",
]


# ----------------------------------------------------------------------------- tables


TABLE_COLUMNS: tuple[str, ...] = (
    "scenario",
    "controller",
    "gain_source",
    "status",
    "settling_time_s",
    "paper_settling_time_s",
    "overshoot_pct",
    "paper_overshoot_pct",
    "sse_pct",
    "paper_sse_pct",
    "iae",
    "energy",
    "total_variation",
)


def table_rows(rep: Reproduction) -> list[dict[str, Any]]:
    """Table 2 rows: ours (worst step, docs/paper-reading.md) beside the paper's printed values."""
    paper = {(r["scenario"], r["controller"]): r for r in rep.paper_table}
    rows = []
    for run in rep.runs:
        p = paper.get((run.scenario, run.controller), {})
        m = run.metrics
        rows.append(
            {
                "scenario": run.scenario,
                "controller": run.controller,
                "gain_source": run.gain_source,
                "status": run.status,
                "settling_time_s": None if m is None else m.worst_settling_time_s,
                "paper_settling_time_s": p.get("settling_time_s"),
                "overshoot_pct": None if m is None else m.worst_overshoot_pct,
                "paper_overshoot_pct": p.get("overshoot_pct"),
                "sse_pct": None if m is None else m.worst_sse_pct,
                "paper_sse_pct": p.get("sse_pct"),
                "iae": None if m is None else m.iae,
                "energy": None if m is None else m.energy,
                "total_variation": None if m is None else m.total_variation,
            }
        )
    return rows


def _fmt(value: Any, digits: int = 3) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}g}" if abs(value) >= 1e-3 or value == 0 else f"{value:.2e}"
    return str(value)


def table_csv(rows: list[dict[str, Any]]) -> str:
    """CSV text of :func:`table_rows` (empty cells for missing values)."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(TABLE_COLUMNS), lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("" if row[k] is None else row[k]) for k in TABLE_COLUMNS})
    return buf.getvalue()


def table_markdown(rows: list[dict[str, Any]]) -> str:
    """Markdown table of :func:`table_rows`, ours / paper side by side."""
    head = (
        "| scenario | controller | gain | status | settling [s] ours / paper "
        "| overshoot [% of step] ours / paper | SSE [% of step] ours / paper | IAE [m s] "
        "| energy [rad² s] "
        "| TV(δ) [rad] |"
    )
    lines = [head, "|" + "---|" * 10]
    for r in rows:
        lines.append(
            f"| {r['scenario']} | {r['controller']} | {r['gain_source']} | {r['status']} "
            f"| {_fmt(r['settling_time_s'])} / {_fmt(r['paper_settling_time_s'])} "
            f"| {_fmt(r['overshoot_pct'])} / {_fmt(r['paper_overshoot_pct'])} "
            f"| {_fmt(r['sse_pct'])} / {_fmt(r['paper_sse_pct'])} "
            f"| {_fmt(r['iae'])} | {_fmt(r['energy'])} | {_fmt(r['total_variation'])} |"
        )
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------- figures


def write_figures(rep: Reproduction, out: Path) -> list[str]:
    """Write the study's figures into ``out``; return their file names.

    Per scenario: ``<scenario>_hinf.png``, the H-inf runs with the paper's gain and ours
    (paper Figs. 6-8), and ``<scenario>_comparison.png``, ours vs FOFTSMC (Figs. 9-11).
    ``lmi_as_printed.png`` shows the runs whose gains solve the LMIs as printed: their limit
    cycles would hide everything else in the per-scenario figures.
    """

    def save(fig: Any, fname: str) -> None:
        save_figure(fig, out / fname, dpi=rep.options.dpi, close=True)
        names.append(fname)

    limit = rep.stern_limit
    names: list[str] = []
    for i, name in enumerate(SCENARIOS):
        runs = [r for r in rep.runs if r.scenario == name and r.bounded]
        hinf = {
            r.label: r.result for r in runs if r.controller == "hinf" and r.gain_source != PLAIN
        }
        if hinf:
            title = f"{name}: H-inf depth control (paper Fig. {6 + i})"
            save(plot_comparison(hinf, title=title, stern_limit=limit), f"{name}_hinf.png")
        comp = {r.label: r.result for r in runs if r.gain_source in ("ours", "-")}
        if comp:
            title = f"{name}: H-inf (ours) vs FOFTSMC (paper Fig. {9 + i})"
            save(plot_comparison(comp, title=title, stern_limit=limit), f"{name}_comparison.png")
    plain = {r.scenario: r.result for r in rep.runs if r.gain_source == PLAIN and r.bounded}
    if plain:
        title = "Gains from the LMIs as printed (u = K x), run in the loop u = K e"
        save(plot_side_by_side(plain, title=title, stern_limit=limit), "lmi_as_printed.png")
    if rep.ramp is not None:
        runs = {"scheduled K(U)": rep.ramp.scheduled.result,
                f"fixed K ({rep.ramp.fixed_surge:g} m/s)": rep.ramp.fixed.result}  # fmt: skip
        title = "Speed ramp: gain schedule vs the fixed 2 m/s gain"
        save(plot_comparison(runs, title=title, stern_limit=limit), "schedule_ramp.png")
    if rep.sensitivity:
        times = [r["settling_time_s"] for r in rep.paper_table]
        fig = plot_sensitivity(rep.sensitivity, (min(times), max(times)))
        save(fig, "settling_sensitivity.png")
    return names


# ----------------------------------------------------------------------------- report


def _matrix(M: Any, digits: int = 4) -> str:
    arr = np.atleast_2d(np.asarray(M, dtype=float))
    return "[" + "; ".join(" ".join(f"{v:.{digits}f}" for v in row) for row in arr) + "]"


def _step_table(rep: Reproduction) -> str:
    lines = [
        "| scenario | controller | gain | step | settling [s] | overshoot [% of step] "
        "| SSE [% of step] |",
        "|---|---|---|---|---|---|---|",
    ]
    for run in rep.runs:
        if run.metrics is None:
            lines.append(
                f"| {run.scenario} | {run.controller} | {run.gain_source} | - "
                f"| {run.status}: {run.message} | - | - |"
            )
            continue
        for s in run.metrics.steps:
            lines.append(
                f"| {run.scenario} | {run.controller} | {run.gain_source} "
                f"| {s.from_depth:g} → {s.to_depth:g} m at {s.start:g} s "
                f"| {_fmt(s.settling_time_s)} | {_fmt(s.overshoot_pct)} | {_fmt(s.sse_pct)} |"
            )
    return "\n".join(lines)


def _loop_eigs(rep: Reproduction, K: Any) -> np.ndarray:
    """Eigenvalues of the loop the controller really closes, A + B K T (e = T x, Eq. 15)."""

    T = guidance_transform(3, rep.plant.surge)
    return np.linalg.eigvals(rep.plant.A + rep.plant.B @ np.atleast_2d(K) @ T)


def _design_line(rep: Reproduction, case: str, d: Any) -> str:

    cert = d.certificate
    beta = "" if d.beta is None else f", beta = {d.beta:.4g}"
    return (
        f"- **{case}** ({d.theorem}): K = {_matrix(d.K)}, alpha = {d.alpha:.4g}{beta}, "
        f"||K||₂ = {cert.gain_norm:.3g} (max_gain {d.max_gain:g}, "
        f"decay rate {d.decay_rate:g} 1/s, effort weight rho = {d.effort_weight:g}); "
        f"certificate {'passed' if cert.passed else 'FAILED'}: independent closed-loop H∞ "
        f"= {cert.closed_loop_hinf:.4g} ≤ alpha, LMI margin = {cert.lmi_margin:.3g}; "
        f"eig(A + B K T) = {format_values(_loop_eigs(rep, d.K), digits=3)}; with depth and "
        f"guidance (4 states, not saturated) {format_values(depth_loop_eigenvalues(d.K), 3)}; "
        f"{_margins(rep, d).summary()}"
    )


def _margins(rep: Reproduction, d: Any) -> Any:
    """Loop margins of a gain in the loop that runs, A + B K T, cut at the plant input."""
    from auvcas.design.margins import design_margins

    return design_margins(rep.plant, d, T=guidance_transform(3, rep.plant.surge))


def depth_loop_eigenvalues(K: Any, z_ref: float = 2.0) -> np.ndarray:
    """Eigenvalues of the whole nonlinear loop (w, q, theta, z) linearised at rest at depth.

    The Jacobian of the nominal closed loop (model, guidance with tanh and atan, the law's
    cancellation) at ``x = (0, 0, 0, z_ref)`` with ``z_ref`` commanded, computed by CasADi;
    the stern plane is unsaturated there.  Unlike ``A + B K T`` it includes the depth
    dynamics and the guidance gain K_z [1/s].
    """
    import casadi as ca

    sc = replace(_scenario("nominal"), gain=np.asarray(K, float).ravel())
    cl = build_closed_loop(sc, _H(np.asarray(K, float).ravel()))
    X = ca.SX.sym("X", cl.n_x)
    J = ca.Function("J", [X], [ca.jacobian(cl.rhs(0.0, X, z_ref, sc.surge, cl.pc, cl.pp)[0], X)])
    return np.linalg.eigvals(np.asarray(J(np.array([0.0, 0.0, 0.0, z_ref]))))


def _design_section(rep: Reproduction) -> str:
    ours = "\n".join(_design_line(rep, n, d) for n, d in rep.designs.items())
    plain = "\n".join(_design_line(rep, n, d) for n, d in rep.plain_designs.items())
    return f"""The controller applies K to the error e = (w, q, theta − theta_D), and theta_D
contains atan(w/U) ≈ w/U (Eq. 15), so the loop it closes near the origin is A + B K T with
T = [[1, 0, 0], [0, 1, 0], [−1/U, 0, 1]], not the A + B K of Eqs. 19–22. Our default design
(`auvcas.design.policy.design`) therefore solves Eqs. 21/24 for the plant in e-coordinates, so that
the
certificate is about the loop that runs (**ours**). For comparison we also solve the LMIs exactly
as printed, for u = K x (**{PLAIN}**), and run those gains in the same closed loop.

Ours (certified on A + B K T):

{ours}

The paper's LMIs as printed (certified on A + B K; the eigenvalues shown are those of the loop
that actually runs, A + B K T):

{plain}"""


def _discussion(rep: Reproduction, rows: list[dict[str, Any]]) -> str:
    """What the numbers mean (the table says what they are)."""
    damped = [
        r["settling_time_s"]
        for r in rows
        if r["settling_time_s"] is not None and r["overshoot_pct"] <= 2.0
    ]
    lost = [r for r in rep.runs if not r.bounded]
    unsettled = [r for r in rows if r["status"] == "not settled"]
    out = []
    if damped:
        out.append(
            f"- **The guidance sets the pace.** Every well-damped run settles in "
            f"{min(damped):.1f}–{max(damped):.1f} s (worst step), whatever the controller and "
            f"gain: with theta_I = {rep.options.theta_I} rad the depth loop's time constant "
            f"1/(U theta_I K_z) = {1 / (2.0 * rep.options.theta_I * 0.4):.1f} s, not the inner "
            "pitch loop, decides. The paper's spread (37–69 s) and its ordering (uncertain "
            "fastest) are therefore not reproduced: at the default guidance our three H-inf "
            "scenarios settle within a few seconds of each other, the paper's 21 s apart. The "
            "sensitivity table below (perturbed scenario) shows how far the guidance moves the "
            "settling time."
        )
    out.append(
        "- **Robustness is cheap here.** The disturbance (1 % of the stern authority) and the "
        "10 % uncertainty barely move the settling time or the error of our designs; what "
        "changes between scenarios is the stern activity (energy and total variation)."
    )
    if unsettled:
        names = ", ".join(f"{r['scenario']} ({r['gain_source']})" for r in unsettled)
        out.append(
            f"- **Not settled:** {names}. The min-alpha gains of the LMIs as printed sit on "
            "their gain bound and chatter the stern plane; that is a property of the objective, "
            "not of the printed LMIs: a feasibility solve at the paper's alpha (case 2) and the "
            "paper's own case-2/3 gains settle."
        )
    for r in lost:
        out.append(f"- **{r.scenario} / {r.label}: {r.status}** — {r.message}.")
    for case, why in rep.refused.items():
        out.append(f"- **{case} / {PAPER_WAY}: refused, not flown** — {why}.")
    out.append(
        "- **What the certificates do not cover:** saturation. Every run saturates the stern "
        "plane right after the start (the initial state has 0.1 rad/s of pitch rate); the "
        "certificate is about the linearised loop without saturation."
    )
    return "\n".join(out)


def _ramp_section(rep: Reproduction) -> str:
    """The scheduled controller against the fixed 2 m/s gain on the ramp (studies.ramp)."""
    if rep.ramp is None:
        return "not run"
    r = rep.ramp
    return (
        f"Speed profile {r.profile.to_text()} (t [s]:U [m/s]); the schedule is designed over "
        "the ramp's speeds and certified at and between its grid points "
        "(`auvcas schedule`); the fixed gain is the 2 m/s design. Per step, measured:\n\n"
        f"```\n{r.table()}\n```\n\nFigure: `schedule_ramp.png`."
    )


def _reader_checks(rep: Reproduction) -> str:
    """The stern plane, FOFTSMC vs H-inf effort, and the climb above the surface, measured."""
    lim = rep.stern_limit
    lines = [
        "| scenario | run | delta range after 5 s [rad] | time at the stern limit [s] "
        "| energy ∫δ² dt [rad² s] | shallowest depth [m] |",
        "|---|---|---|---|---|---|",
    ]
    for r in rep.runs:
        if r.result is None or not r.bounded or r.gain_source not in ("ours", "paper", "-"):
            continue
        res = r.result
        late = res.t > 5.0
        sat = float(np.sum(np.abs(res.delta[:-1]) >= lim * (1 - 1e-9)) * res.dt)
        lines.append(
            f"| {r.scenario} | {r.label} | {res.delta[late].min():+.3f} … "
            f"{res.delta[late].max():+.3f} | {sat:.2f} | {r.metrics.energy:.3g} "
            f"| {res.z.min():+.3f} |"
        )
    return (
        "\n".join(lines)
        + f"""

- **The stern plane.** The paper's figure keeps δ within −0.12 … 0.15 rad; the stern limit
  here is ±{lim:.3f} rad. Every run starts at x0 = (0.1, 0.1, 0.1, 0) (0.1 rad/s of pitch
  rate at t = 0), which saturates the stern plane for the first fraction of a second; after
  that the ranges above hold. Likely reasons for the difference: the paper's figure may come
  from a run without the initial offset, or show a differently scaled signal (it prints no
  stern limit).
- **FOFTSMC vs H-inf effort.** Compare the energy column: our FOFTSMC is a standard design,
  not the paper's ref. [6], so the paper's claim that FOFTSMC uses more energy can only be
  checked against ours.
- **The climb above the surface.** Every run first rises (the shallowest depth is negative:
  above z = 0) because it starts with 0.1 rad nose up at z = 0; the model has no free
  surface, and we simulate it as written.
"""
    )


def report_markdown(rep: Reproduction, rows: list[dict[str, Any]], figures: list[str]) -> str:
    """The ``report.md`` text: setup, LMI results, the paper audit, Table 2 and figures."""
    o = rep.options
    v = rep.versions
    findings = "\n".join(f"- {f}" for f in rep.audit.findings)
    figs = "\n\n".join(f"![{f}]({f})" for f in figures)
    return f"""# auvcas reproduction of the paper's study

Generated by `auvcas reproduce` in {time.perf_counter() - rep.started:.1f} s ({rep.seconds:.1f} s of
designs, missions and the sensitivity study, the rest figures and files); backend
{", ".join(f"`{b}`" for b in rep.backends_used)} (asked for `{o.backend}`), dt = {o.dt} s.

## Setup

- Vehicle: the normalised preset back-solved from the paper's printed A, B at U = 2 m/s
  (docs/paper-reading.md); stern limit ±{np.degrees(rep.stern_limit):.0f}°.
- Design plant (Jacobian at the origin, U = {rep.plant.surge:g} m/s):
  A = {_matrix(rep.plant.A)}, B = {_matrix(rep.plant.B)}.
- Guidance (Theorem 1): theta_I = {o.theta_I} rad (not printed in the paper), K_z = 0.4.
- Depth command 2 m → 8 m (200 s) → 6 m (400 s); x0 = (0.1, 0.1, 0.1, 0).
- Disturbance (perturbed, uncertain): omega(t) = sin(t)(1,1,1), D_i from g1 = g2 = 0.01,
  eps = 0.001; D_o = (0, 0.01, 0) (our defaults; the paper prints none).
  Uncertainty: M Δ(t) N x with Δ(t) = diag(sin t, cos t, sin 2t), M = I, N as printed.
- FOFTSMC: our own standard design (the paper's ref. [6] is not available), see
  `auvcas.control.foftsmc.FOFTSMC`.
- Software: python {v["python"]}, casadi {v["casadi"]}, cvxpy {v["cvxpy"]},
  clarabel {v["clarabel"]}, numpy {v["numpy"]}, scipy {v["scipy"]}.

## LMI gains synthesised here (each certified outside the solver)

{_design_section(rep)}

## The paper's printed LMI results, checked (docs/paper-reading.md)

{findings}

## Table 2, ours beside the paper's (worst of the three steps; settling = 2 % band)

{table_markdown(rows)}
"-" marks a value that does not exist (not settled by the end of a step, or a run that
left the envelope of pitch within ±90° and depth error within ±{MAX_DEPTH_ERROR_M:g} m).
The paper's Table 2 settling times cannot be tied to a definition
(docs/paper-reading.md); ours use the 2 % band of each step.

## Per-step metrics

{_step_table(rep)}

## Discussion

{_discussion(rep, rows)}

## What a paper reader checks first

{_reader_checks(rep)}

## Gain scheduling on a speed ramp (perturbed scenario)

{_ramp_section(rep)}

## Settling time against the guidance parameters (perturbed scenario)

{sensitivity_markdown(rep.sensitivity)}

## Figures

{figs}
"""


def results_dict(rep: Reproduction, rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Everything in the tables plus gains, certificates, versions and options (results.json)."""
    runs = []
    for r in rep.runs:
        runs.append(
            {
                "scenario": r.scenario,
                "controller": r.controller,
                "gain_source": r.gain_source,
                "gain": r.gain,
                "status": r.status,
                "message": r.message,
                "seconds": r.seconds,
                "metrics": None if r.metrics is None else r.metrics.to_dict(),
            }
        )
    return {
        "settling_sensitivity": [dataclasses.asdict(r) for r in rep.sensitivity],
        "options": {
            "backend": rep.options.backend,
            "backends_used": rep.backends_used,
            "dt": rep.options.dt,
            "theta_I": rep.options.theta_I,
            "envelope": {"max_pitch_rad": MAX_PITCH_RAD, "max_depth_error_m": MAX_DEPTH_ERROR_M},
        },
        "versions": rep.versions,
        "plant": {"A": rep.plant.A, "B": rep.plant.B, "C": rep.plant.C, "surge": rep.plant.surge},
        "designs": {
            name: {**d.to_dict(), "margins": _margins(rep, d).to_dict()}
            for name, d in rep.designs.items()
        },
        "paper_audit": rep.audit.to_dict(),
        "table2": rows,
        "runs": runs,
        "seconds": rep.seconds,
    }


def prepare_output_dir(out: str | os.PathLike) -> Path:
    """Check, before the (long) study starts, that the output set can be written to ``out``.

    ``out`` must be new, empty, or an earlier auvcas set holding only the files of its
    manifest, a real folder of this user without links
    (:func:`auvcas.core._io.check_output_folder`).

    Raises
    ------
    OSError
        With a message naming the folder.
    """
    return _io.check_output_folder(out)


def write_outputs(
    rep: Reproduction,
    out: str | os.PathLike,
    extra: Callable[[Path], list[Path]] | None = None,
) -> list[Path]:
    """Write all files of a reproduction into ``out`` as one set, atomically.

    The set is written into a temporary sibling folder and swapped in whole, with a
    ``manifest.json`` written last (:class:`auvcas.core._io.atomic_folder`): a killed run leaves
    the previous set untouched, never a mix.  ``extra(tmp)``, if given, writes more files
    of the same set (e.g. the extended study) and returns their paths.

    Raises
    ------
    OSError
        If ``out`` cannot be created or written (the CLI turns it into ``error: ...``).
    """
    rows = table_rows(rep)
    with _io.atomic_folder(out) as tmp:
        figures = write_figures(rep, tmp)
        names = list(figures)
        for name, text in (
            ("table2.csv", table_csv(rows)),
            ("table2.md", table_markdown(rows)),
            ("report.md", report_markdown(rep, rows, figures)),
            ("results.json", _io.dumps(results_dict(rep, rows)) + "\n"),
        ):
            (tmp / name).write_text(text, encoding="utf-8")
            names.append(name)
        if extra is not None:
            names += [str(Path(p).relative_to(tmp)) for p in extra(tmp)]
    final = Path(out).absolute()
    rep.files = [*names, _io.MANIFEST]
    return [final / n for n in rep.files]
