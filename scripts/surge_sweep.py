"""Linearise and design the H-infinity gain across surge speeds; plot gains and alpha vs U.

Usage: ``python scripts/surge_sweep.py [--out DIR] [--surges 0.5,1,1.5,2,2.5,3]
[--scenario perturbed] [--max-gain G] [--decay-rate R]``.  Calls
:func:`auvcas.design.surge_sweep.surge_sweep` (no logic here), prints its table (failed designs as
rows
with their solver status) and writes ``surge_sweep.json``, ``surge_sweep_plant.png`` (A, B
and open-loop eigenvalues vs U) and ``surge_sweep_design.png`` (gains, ||K|| and certified
alpha vs the independent closed-loop norm) into DIR (default ``auvcas-explore``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import auvcas
from auvcas.cli import ArgumentParser
from auvcas.core.names import ScenarioName
from auvcas.design import surge_sweep
from auvcas.sim import plotting


def _speeds(text: str) -> list[float]:
    try:
        return [float(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated speeds in m/s, got {text!r}"
        ) from None


def main(argv: list[str] | None = None) -> int:
    """Parse arguments, run the sweep, print the tables and write the files."""
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out", type=Path, default=Path("auvcas-explore"), metavar="DIR", help="output folder"
    )
    parser.add_argument(
        "--surges",
        type=_speeds,
        default=[0.5, 1.0, 1.5, 2.0, 2.5, 3.0],
        metavar="U1,U2,...",
        help="comma-separated surge speeds [m/s] (default 0.5,1,1.5,2,2.5,3)",
    )
    parser.add_argument(
        "--scenario",
        choices=[str(n) for n in ScenarioName],
        default="perturbed",
        help="LMI of the design",
    )
    parser.add_argument("--max-gain", type=float, default=None, help="bound on ||K||_2")
    parser.add_argument("--decay-rate", type=float, default=None, help="decay rate [1/s]")
    args = parser.parse_args(argv)
    changes = {k: v for k, v in (("max_gain", args.max_gain), ("decay_rate", args.decay_rate))
               if v is not None}  # fmt: skip
    try:
        options = auvcas.LMIOptions.for_scenario(args.scenario, **changes)
        sweep = surge_sweep.surge_sweep(args.surges, args.scenario, options=options)
    except ValueError as exc:
        parser.error(str(exc))
    args.out.mkdir(parents=True, exist_ok=True)
    auvcas.write_json(args.out / "surge_sweep.json", sweep.to_dict())
    plotting.save_figure(plotting.plot_plant_vs_surge(sweep), args.out / "surge_sweep_plant.png")
    plotting.save_figure(plotting.plot_design_vs_surge(sweep), args.out / "surge_sweep_design.png")
    print(
        f"{sweep.scenario} design, max_gain = {sweep.max_gain:g}, "
        f"decay_rate = {sweep.decay_rate:g} 1/s"
    )
    print(sweep.table())
    print(sweep.certificate_table())
    print(f"wrote surge_sweep.json, surge_sweep_plant.png, surge_sweep_design.png to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
