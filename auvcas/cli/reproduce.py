"""``auvcas reproduce``: the paper's study -- Table 2, figures, report -- into one folder."""

from __future__ import annotations

import argparse
import sys
import time

from auvcas.cli._common import positive, print_json
from auvcas.cli._vehicle_arg import add_vehicle_argument, vehicle_from_args
from auvcas.core.names import BACKEND_NAMES, DEFAULT_BACKEND, MISSION_DURATION

HELP = "reproduce the paper's study: all scenarios x {H-inf, FOFTSMC}, Table 2, figures, report"


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``reproduce`` sub-command to ``sub``."""
    p = sub.add_parser(
        "reproduce",
        help=HELP,
        description=(
            "Run the three scenarios (nominal, perturbed, uncertain) with the H-infinity "
            "controller -- once with the paper's printed gains, once with gains synthesised "
            "and certified here -- and with the FOFTSMC comparison controller. Writes "
            "table2.csv, table2.md, report.md (paper vs ours, and the inconsistencies found in "
            "the paper's printed LMI results), results.json and PNG figures into DIR. Progress "
            "lines go to stderr. With --vehicle other than paper (e.g. remus100) it runs the "
            "same study on that vehicle at its nominal speed with our designs, FOFTSMC and a "
            "PID baseline (the paper's printed gains belong to its normalised vehicle). How "
            "auvcas reads the paper: docs/paper-reading.md."
        ),
    )
    p.add_argument(
        "--out",
        default="auvcas-out",
        metavar="DIR",
        help="output folder, created if needed (default auvcas-out)",
    )
    p.add_argument(
        "--backend",
        choices=BACKEND_NAMES,
        default=str(DEFAULT_BACKEND),
        help="simulation backend (default c: generated, compiled C)",
    )
    p.add_argument(
        "--dt", type=positive, default=0.01, metavar="S", help="integration step [s] (default 0.01)"
    )
    p.add_argument(
        "--approach-angle",
        type=positive,
        default=0.1,
        metavar="RAD",
        help="guidance maximum approach angle theta_I [rad] (default 0.1)",
    )
    add_vehicle_argument(p)
    p.add_argument(
        "--json",
        action="store_true",
        help="print one JSON object (the Table 2 rows and file names) on stdout",
    )
    p.add_argument(
        "--extended",
        action="store_true",
        help="also run the extended study (servo, 10 Hz ZOH, noise, faults; H-inf, FOFTSMC, "
        "PID): extended.csv, extended.md, extended_*.png (~35 s more)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``auvcas reproduce``."""
    from pathlib import Path

    from auvcas.core._io import output_lock
    from auvcas.sim.closed_loop import check_steps
    from auvcas.studies.reproduce_report import prepare_output_dir

    check_steps(args.dt, MISSION_DURATION)  # before any design or run: a clear exit 2
    out = prepare_output_dir(Path(args.out))
    with output_lock(out):  # a second run into the same folder is refused
        return _run(args, out)


def _run(args: argparse.Namespace, out) -> int:
    from auvcas.studies.extended import run_extended, write_extended
    from auvcas.studies.reproduce import ReproduceOptions, run_reproduction
    from auvcas.studies.reproduce_report import table_rows, write_outputs

    t0 = time.perf_counter()

    def say(msg: str) -> None:
        print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", file=sys.stderr, flush=True)

    vehicle = vehicle_from_args(args)
    if vehicle.name != "paper":
        return _vehicle_study(args, vehicle, out, say)

    rep = run_reproduction(
        ReproduceOptions(backend=args.backend, dt=args.dt, theta_I=args.approach_angle),
        progress=say,
    )
    extra = None
    if args.extended:
        rows, results = run_extended(progress=say)

        def extra(tmp):
            return write_extended(rows, results, tmp)

    files = write_outputs(rep, out, extra)
    say(f"wrote {len(files)} files into {out}/")
    if args.json:
        print_json(
            {
                "out": str(out),
                "files": [f.name for f in files],
                "table2": table_rows(rep),
                "seconds": time.perf_counter() - t0,
            }
        )
    else:
        print((out / "table2.md").read_text(encoding="utf-8"))
        print(f"report: {out / 'report.md'}")
    return 0


def _vehicle_study(args: argparse.Namespace, vehicle, out, say) -> int:
    """The study on another vehicle (:mod:`auvcas.studies.vehicle`)."""
    from auvcas.studies.vehicle import run_vehicle_study, table_rows, write_study

    study = run_vehicle_study(vehicle, backend=args.backend, dt=args.dt, progress=say)
    files = write_study(study, out)
    say(f"wrote {len(files)} files into {out}/")
    if args.json:
        print_json({"out": str(out), "files": [f.name for f in files], "table": table_rows(study)})
    else:
        print((out / "table.md").read_text(encoding="utf-8"))
        print(f"report: {out / 'report.md'}")
    return 0
