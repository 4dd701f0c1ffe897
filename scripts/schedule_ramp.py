"""Scheduled controller vs the fixed gain designed at 2 m/s on a surge ramp 0.8 -> 2.5 m/s.

Usage: ``python scripts/schedule_ramp.py [--out DIR] [--scenario perturbed] [--backend c]
[--duration S]``.  Calls :func:`auvcas.studies.ramp.compare_on_ramp` (no logic here),
prints its per-step table (settling, overshoot, time at the stern limit) and the frozen-U
summary, and writes ``schedule_ramp.json`` and ``schedule_ramp.png`` (depth, stern angle,
pitch of both runs) into DIR (default ``auvcas-explore``).
"""

from __future__ import annotations

from pathlib import Path

import auvcas
from auvcas.cli import ArgumentParser, positive
from auvcas.core.names import BackendName, ScenarioName
from auvcas.sim import plotting
from auvcas.studies.ramp import compare_on_ramp


def main(argv: list[str] | None = None) -> int:
    """Parse arguments, run the comparison, print the table and write the files."""
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out", type=Path, default=Path("auvcas-explore"), metavar="DIR", help="output folder"
    )
    parser.add_argument(
        "--scenario", choices=[str(n) for n in ScenarioName], default="perturbed", help="case"
    )
    parser.add_argument(
        "--backend", choices=[str(n) for n in BackendName], default="c", help="backend (c)"
    )
    parser.add_argument("--duration", type=positive, default=None, help="mission length [s]")
    args = parser.parse_args(argv)
    cmp = compare_on_ramp(args.scenario, backend=args.backend, duration=args.duration)
    args.out.mkdir(parents=True, exist_ok=True)
    auvcas.write_json(args.out / "schedule_ramp.json", cmp.to_dict())
    fig = plotting.plot_depth_stern_pitch(
        {
            "scheduled K(U)": cmp.scheduled.result,
            f"fixed K ({cmp.fixed_surge:g} m/s)": cmp.fixed.result,
        },
        stern_limit=cmp.scheduled.result.scenario.controller_vehicle.stern_limit,
    )
    plotting.save_figure(fig, args.out / "schedule_ramp.png", close=True)
    print(f"speed profile {cmp.profile.to_text()} (t [s]:U [m/s]), backend {cmp.backend}")
    print(cmp.table())
    print(f"wrote schedule_ramp.json, schedule_ramp.png to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
