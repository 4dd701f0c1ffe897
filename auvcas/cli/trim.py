"""``auvcas trim``: the level-flight trim (theta0, delta0, w0) of a vehicle per surge speed."""

from __future__ import annotations

import argparse
import math

from auvcas.cli._common import print_json, speed_list, speed_range
from auvcas.cli._vehicle_arg import (
    add_extrapolation_argument,
    add_vehicle_argument,
    check_speed_range,
    vehicle_from_args,
)

HELP = "level-flight trim (pitch theta0, stern angle delta0, heave w0) per surge speed"

DESCRIPTION = """\
Solve the level-flight trim of the vehicle (w' = q' = 0 with q = 0 and depth rate 0) at
each surge speed: the pitch theta0, the stern-plane angle delta0 and the heave velocity w0
that hold depth.  A vehicle with W != B or x_G != x_B needs them; the paper's vehicle trims
at the origin.  A speed whose trim needs a stern angle beyond the stern limit is marked
'no level trim within the stern limit', with the angle it would need.

Speeds: --surge U[,U,...] or --surge-range A:B[:N] (N speeds from A to B, default 6);
default: the vehicle's speed_range in 6 speeds.
"""

#: Stern limit [rad] of the unbounded trim solved to report what an out-of-limit speed needs.
_UNBOUNDED_STERN = 1.5


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``trim`` sub-command to ``sub``."""
    p = sub.add_parser(
        "trim",
        help=HELP,
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_vehicle_argument(p)
    add_extrapolation_argument(p)
    group = p.add_mutually_exclusive_group()
    group.add_argument(
        "--surge",
        type=speed_list,
        default=None,
        metavar="U[,U...]",
        help="surge speed(s) U, > 0: m/s, or with a unit (3kn)",
    )
    group.add_argument(
        "--surge-range",
        type=speed_range,
        default=None,
        metavar="A:B[:N]",
        help="N surge speeds evenly from A to B [m/s] (N default 6)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.set_defaults(func=run)


def trim_rows(vehicle, speeds) -> list[dict]:
    """One JSON-ready row per speed: the trim, or why there is none within the stern limit.

    Keys: ``surge [m/s], within_limit, theta0 [rad], theta0_deg, delta0 [rad], delta0_deg,
    w0 [m/s], residual`` and ``reason`` (None when a trim within the limit exists).  For a
    speed beyond the stern limit ``theta0, delta0, w0`` are those of the trim the vehicle
    would need with an unbounded stern plane (None if even that has no solution).
    """
    import dataclasses

    from auvcas.model.trim import TrimError, trim

    rows = []
    for U in speeds:
        row: dict = {"surge": float(U), "within_limit": True, "reason": None}
        try:
            tr = trim(vehicle, U)
        except TrimError as exc:
            row.update(within_limit=False, reason=" ".join(str(exc).split()))
            try:
                tr = trim(dataclasses.replace(vehicle, stern_limit=_UNBOUNDED_STERN), U)
            except TrimError:
                tr = None
        if tr is None:
            row.update(theta0=None, theta0_deg=None, delta0=None, delta0_deg=None, w0=None)
            row["residual"] = None
        else:
            row.update(
                theta0=tr.theta,
                theta0_deg=math.degrees(tr.theta),
                delta0=tr.delta,
                delta0_deg=math.degrees(tr.delta),
                w0=tr.w,
                residual=tr.residual,
            )
        rows.append(row)
    return rows


def _speeds(args: argparse.Namespace, vehicle) -> list[float]:
    if args.surge is not None:
        return list(args.surge)
    lo, hi, n = args.surge_range if args.surge_range is not None else (*vehicle.speed_range, 6)
    if n == 1:
        return [lo]
    return [lo + (hi - lo) * i / (n - 1) for i in range(n)]


def run(args: argparse.Namespace) -> int:
    """Run ``auvcas trim``."""

    vehicle = vehicle_from_args(args)
    speeds = _speeds(args, vehicle)
    check_speed_range(args, vehicle, speeds, "--surge" if args.surge else "--surge-range")
    rows = trim_rows(vehicle, speeds)
    limit = vehicle.stern_limit
    if args.json:
        print_json(
            {
                "vehicle": vehicle.name,
                "stern_limit": limit,
                "stern_limit_deg": math.degrees(limit),
                "speed_range": list(vehicle.speed_range),
                "trims": rows,
            }
        )
        return 0
    print(
        f"level-flight trim of {vehicle.name} (stern limit {limit:.4g} rad = "
        f"{math.degrees(limit):.3g} deg; speed range {vehicle.speed_range[0]:g}-"
        f"{vehicle.speed_range[1]:g} m/s)"
    )
    print(
        f"{'U [m/s]':>8} {'theta0 [rad]':>13} {'[deg]':>7} {'delta0 [rad]':>13} {'[deg]':>7} "
        f"{'w0 [m/s]':>10}"
    )
    for r in rows:
        if r["theta0"] is None:
            print(f"{r['surge']:8.4g}  no trim found: {r['reason']}")
            continue
        line = (
            f"{r['surge']:8.4g} {r['theta0']:13.5g} {r['theta0_deg']:7.3g} "
            f"{r['delta0']:13.5g} {r['delta0_deg']:7.3g} {r['w0']:10.4g}"
        )
        if not r["within_limit"]:
            line += "  no level trim within the stern limit (needs this delta0)"
        print(line)
    return 0
