"""``auvcas simulate --replay FILE``: re-run one Monte Carlo case with full trajectories."""

from __future__ import annotations

import argparse
import sys

from auvcas.cli._common import print_json
from auvcas.core._io import prepare_dir
from auvcas.core.names import RunStatus


def run_replay(args: argparse.Namespace) -> int:
    """Re-run ``args.replay``, save its figure, print its metrics beside the campaign's.

    Exit status 0, or 3 when the run is unbounded or diverged (as ``auvcas simulate``).
    """
    from auvcas.campaign.report import replay
    from auvcas.sim.plotting import plot_depth_stern_pitch, save_figure

    rep = replay(args.replay)
    fig_path = None
    if rep.result is not None:
        folder = args.out if args.out is not None else args.replay.parent
        prepare_dir(folder)
        fig_path = folder / f"{args.replay.stem}.png"
        limit = rep.result.scenario.controller_vehicle.stern_limit
        fig = plot_depth_stern_pitch({f"run {rep.index}": rep.result}, stern_limit=limit)
        save_figure(fig, fig_path, close=True)
        if args.out is not None:
            rep.result.to_csv(args.out / "trajectory.csv")
    runaway = rep.status in (RunStatus.UNBOUNDED, RunStatus.DIVERGED)
    if runaway:
        print(f"warning: run {rep.status}", file=sys.stderr)
    if args.json:
        print_json({
            "case": rep.case, "index": rep.index, "status": rep.status,
            "metrics": rep.metrics, "batch_metrics": rep.batch_metrics,
            "max_abs_diff": rep.max_abs_diff,
            "figure": None if fig_path is None else str(fig_path),
        })  # fmt: skip
        return 3 if runaway else 0
    print(f"replay of run {rep.index} ({rep.case}): status {rep.status}")
    print(f"{'metric':<20}{'replay':>24}{'campaign':>24}")
    for k, v in rep.metrics.items():
        print(f"{k:<20}{v:>24.12g}{rep.batch_metrics[k]:>24.12g}")
    print(f"max |replay - campaign| = {rep.max_abs_diff:.3g}")
    if fig_path is not None:
        print(f"wrote {fig_path}")
    return 3 if runaway else 0
