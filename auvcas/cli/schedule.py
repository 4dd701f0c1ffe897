"""``auvcas schedule``: a certified surge-speed gain schedule K(U) and its dense check."""

from __future__ import annotations

import argparse
from pathlib import Path

from auvcas.cli._common import (
    add_scenario_argument,
    lmi_options,
    number,
    positive,
    print_json,
    whole_number,
)
from auvcas.cli._vehicle_arg import add_vehicle_argument, vehicle_from_args
from auvcas.core._io import prepare_dir
from auvcas.core.names import MAX_SCHEDULE_POINTS as DEFAULT_MAX_POINTS

HELP = "design a certified surge-speed gain schedule K(U) (grid or polytopic LMI)"

DESCRIPTION = """\
Design the scenario's H-infinity gain across surge speeds and certify it on and between
the grid points.  --method grid solves the scenario's LMI (Theorem 3 or 4) at each of
--points speeds from --surge-min to --surge-max; --method polytopic solves one LMI per
vertex of a triangle containing (U, U^2) over the interval with a common Lyapunov matrix
(valid for every U in it and any rate of change of U).  K(U) is interpolated
piecewise-linearly per entry and clamped at the ends.  Between the points the loop of the
interpolated gain is checked at frozen U on a grid 10x denser (Hurwitz with a margin, and
H-infinity norm <= the stated bound); failing intervals are refined, and a schedule that
still fails exits 1 naming the interval.  --out DIR writes schedule.json and schedule.png.
"""


_points = whole_number(2, DEFAULT_MAX_POINTS)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``schedule`` sub-command to ``sub``."""
    p = sub.add_parser(
        "schedule",
        help=HELP,
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_scenario_argument(p, required=True)
    p.add_argument(
        "--surge-min",
        type=positive,
        default=None,
        metavar="U",
        help="[m/s] (default 0.5, or the vehicle's lowest speed if higher)",
    )
    p.add_argument("--surge-max", type=positive, default=None, metavar="U",
                   help="[m/s] (default 3, or the vehicle's highest speed if lower)")  # fmt: skip
    p.add_argument(
        "--points",
        type=_points,
        default=26,
        metavar="N",
        help=f"grid points, 2 to {DEFAULT_MAX_POINTS} (26)",
    )
    p.add_argument("--method", choices=("grid", "polytopic"), default="grid", help="(grid)")
    add_vehicle_argument(p)
    p.add_argument("--max-gain", type=number, default=None, metavar="G",
                   help="bound on ||K||_2 (default: the scenario's, 20)")  # fmt: skip
    p.add_argument("--decay-rate", type=number, default=None, metavar="R",
                   help="poles left of -R at the grid points [1/s] (default 0.1)")  # fmt: skip
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="write DIR/schedule.json and DIR/schedule.png")  # fmt: skip
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.set_defaults(func=run)


#: Default design range [m/s], cut to the vehicle's ``speed_range``.
DEFAULT_RANGE = (0.5, 3.0)


def run(args: argparse.Namespace) -> int:
    """Run ``auvcas schedule``."""
    import numpy as np

    from auvcas.design.schedule import design_schedule
    from auvcas.sim import plotting

    vehicle = vehicle_from_args(args)
    # defaults: 0.5-3 m/s, cut to the vehicle's envelope (remus100: 0.5-2.5 m/s)
    lo, hi = (
        max(DEFAULT_RANGE[0], vehicle.speed_range[0]),
        min(DEFAULT_RANGE[1], vehicle.speed_range[1]),
    )
    args.surge_min = lo if args.surge_min is None else args.surge_min
    args.surge_max = hi if args.surge_max is None else args.surge_max
    if not args.surge_min < args.surge_max:
        raise ValueError(
            f"--surge-min ({args.surge_min:g}) must be below --surge-max ({args.surge_max:g})"
        )
    changes = {}
    if args.max_gain is not None:
        changes["max_gain"] = args.max_gain
    if args.decay_rate is not None:
        changes["decay_rate"] = args.decay_rate
    options = lmi_options(args.scenario, changes)  # checked before any solve
    grid = np.linspace(args.surge_min, args.surge_max, args.points)
    sched = design_schedule(
        args.scenario, grid, vehicle=vehicle, method=args.method, options=options
    )
    if args.out is not None:
        prepare_dir(args.out)
        sched.save(args.out / "schedule.json")
        plotting.save_figure(plotting.plot_schedule(sched), args.out / "schedule.png", close=True)
    if args.json:
        print_json(sched.to_dict())
        return 0
    dc = sched.dense_check
    print(
        f"{sched.method} schedule, scenario {sched.scenario}, vehicle {sched.vehicle}: "
        f"{sched.grid.size} points on [{sched.grid[0]:g}, {sched.grid[-1]:g}] m/s, "
        f"certified, {sched.design_time_s:.2f} s"
    )
    print(
        f"{'U [m/s]':>8} {'k_w':>9} {'k_q':>9} {'k_theta':>9} {'alpha':>10} {'max Re':>9} "
        f"{'run Re':>9}"
    )
    for c in sched.certificates:
        run = c.running_eigenvalues
        run_re = float("nan") if run is None else float(np.max(run.real))
        print(
            f"{c.surge:8.3f} {c.K[0]:9.4f} {c.K[1]:9.4f} {c.K[2]:9.4f} {c.alpha:10.4g} "
            f"{float(np.max(c.eigenvalues.real)):9.4f} {run_re:9.4f}"
        )
    print(
        "max Re: largest real part of eig(A + B K T) [1/s]; run Re: of the running loop "
        "(w, q, theta, z) with the guidance closed (must be < 0)"
    )
    print(f"bound {sched.bound:.6g}; interpolation: {sched.interpolation}")
    print(
        f"dense check ({dc.surges.size} frozen-U points): worst norm {dc.worst_norm:.6g} at "
        f"U = {dc.worst_surge:g} m/s; worst max Re(eig) {dc.worst_max_real_eigenvalue:.4g} 1/s "
        f"at U = {dc.worst_eigenvalue_surge:g} m/s (margin {dc.margin:g}); running loop worst "
        f"max Re(eig) {dc.worst_running_max_real_eigenvalue:.4g} 1/s (must be < 0)"
    )
    if dc.local_bounds is not None:
        ratio = float(np.max(dc.norms / dc.local_bounds))
        print(
            "dense-check bound: local, alpha interpolated between the two neighbouring grid "
            f"points (worst norm / local bound = {ratio:.3g})"
        )
    else:
        print(f"dense-check bound: the schedule's bound {sched.bound:.6g} (global)")
    if sched.polytopic is not None:
        cons = sched.polytopic["conservatism"]
        if cons.get("grid_bound") is not None:
            print(
                f"polytopic bound {cons['polytopic_bound']:.6g} vs grid bound "
                f"{cons['grid_bound']:.6g}: {cons['ratio']:.3g}x"
            )
    if args.out is not None:
        print(f"wrote {args.out / 'schedule.json'} and {args.out / 'schedule.png'}")
    return 0
