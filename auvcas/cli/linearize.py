"""``auvcas linearize``: A, B, C of the diving plane at a surge speed and operating point."""

from __future__ import annotations

import argparse

from auvcas.cli._common import format_matrix, positive, print_json, vector3
from auvcas.cli._vehicle_arg import add_vehicle_argument, vehicle_from_args
from auvcas.model.dynamics import DivingPlaneModel

HELP = "linearise the diving-plane model (A, B, C of Eq. 12) at a surge speed"


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``linearize`` sub-command to ``sub``."""
    p = sub.add_parser(
        "linearize",
        help=HELP,
        description=(
            "Linearise the (w, q, theta) dynamics of a vehicle (default the paper's) at surge "
            "speed U and "
            "operating point (w0, q0, theta0). 'jacobian' uses exact CasADi Jacobians; 'paper' "
            "uses the quasi-linear matrices of Eq. 12 (at U = 2 they equal the printed A, B)."
        ),
    )
    p.add_argument(
        "--surge",
        type=positive,
        default=None,
        metavar="U",
        help="surge speed U [m/s], > 0 (default: the vehicle's nominal speed)",
    )
    add_vehicle_argument(p)
    p.add_argument(
        "--point",
        type=vector3,
        default=(0.0, 0.0, 0.0),
        metavar="w,q,theta",
        help="operating point w0 [m/s], q0 [rad/s], theta0 [rad] (default 0,0,0)",
    )
    p.add_argument(
        "--method",
        choices=("jacobian", "paper"),
        default="jacobian",
        help="linearisation method (default jacobian)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``auvcas linearize``."""

    vehicle = vehicle_from_args(args)
    plant = DivingPlaneModel(vehicle).linearize(
        surge=args.surge or vehicle.nominal_speed, point=args.point, method=args.method
    )
    if args.json:
        print_json(
            {
                "A": plant.A,
                "B": plant.B,
                "C": plant.C,
                "surge": plant.surge,
                "vehicle": vehicle.name,
                "point": list(plant.point),
                "method": plant.method,
            }
        )
        return 0
    print(
        f"surge U = {plant.surge:g} m/s, point (w, q, theta) = {plant.point}, "
        f"method = {plant.method}"
    )
    print("state x = (w [m/s], q [rad/s], theta [rad]); input delta [rad]; output theta [rad]")
    print(format_matrix("A", plant.A))
    print(format_matrix("B", plant.B))
    print(format_matrix("C", plant.C))
    return 0
