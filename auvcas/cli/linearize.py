"""``auvcas linearize``: A, B, C of the diving plane at surge speeds and an operating point."""

from __future__ import annotations

import argparse

from auvcas.cli._common import format_matrix, print_json, speed_list, vector3
from auvcas.cli._vehicle_arg import (
    add_extrapolation_argument,
    add_vehicle_argument,
    check_speed_range,
    vehicle_from_args,
)

HELP = "linearise the diving-plane model (A, B, C of Eq. 12) at surge speeds"


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``linearize`` sub-command to ``sub``."""
    p = sub.add_parser(
        "linearize",
        help=HELP,
        description=(
            "Linearise the (w, q, theta) dynamics of a vehicle (default the paper's) at surge "
            "speed U and operating point (w0, q0, theta0), and print A, B, C with the "
            "open-loop eigenvalues of A. 'jacobian' uses exact CasADi Jacobians; 'paper' "
            "uses the quasi-linear matrices of Eq. 12 (at U = 2 they equal the printed A, B). "
            "--at trim takes the point at the vehicle's level-flight trim at each speed "
            "(see 'auvcas trim'). A point starting with '-' is written --point=-0.068,0,-0.046."
        ),
    )
    p.add_argument(
        "--surge",
        type=speed_list,
        default=None,
        metavar="U[,U...]",
        help="surge speed(s) U, > 0: m/s, or with a unit (3kn) (default: the vehicle's nominal "
        "speed)",
    )
    add_vehicle_argument(p)
    add_extrapolation_argument(p)
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--point",
        type=vector3,
        default=None,
        metavar="w,q,theta",
        help="operating point w0 [m/s], q0 [rad/s], theta0 [rad] (default 0,0,0); "
        "write --point=-0.1,0,0 when it starts with '-'",
    )
    where.add_argument(
        "--at",
        choices=("origin", "trim"),
        default=None,
        help="operating point: 'origin' (0,0,0, the default) or 'trim' (level-flight trim "
        "at each speed)",
    )
    p.add_argument(
        "--method",
        choices=("jacobian", "paper"),
        default="jacobian",
        help="linearisation method (default jacobian)",
    )
    p.add_argument(
        "--export",
        default=None,
        metavar="FILE.npz|FILE.mat",
        help="also write A, B, C, D, the speed and the point to FILE (.npz for numpy.load, "
        ".mat for MATLAB/scipy.io.loadmat); one speed only",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.set_defaults(func=run)


def _eig_pairs(A) -> list[list[float]]:
    import numpy as np

    eig = np.linalg.eigvals(A)
    eig = eig[np.lexsort((eig.imag, eig.real))]
    return [[float(e.real), float(e.imag)] for e in eig]


def _fmt_eig(pairs) -> str:
    return ", ".join(f"{re:.4g}" if im == 0 else f"{re:.4g}{im:+.4g}j" for re, im in pairs)


def linearizations(vehicle, speeds, *, at: str | None, point, method: str) -> list:
    """``(plant, delta0)`` per speed; ``delta0`` is the trim's stern angle for ``at='trim'``."""
    from auvcas.model.dynamics import DivingPlaneModel
    from auvcas.model.trim import trim

    model = DivingPlaneModel(vehicle)
    out = []
    for U in speeds:
        if at == "trim":
            tr = trim(vehicle, U)
            out.append((model.linearize(surge=U, point=tr.point, method=method), tr.delta))
        else:
            pt = (0.0, 0.0, 0.0) if point is None else point
            out.append((model.linearize(surge=U, point=pt, method=method), 0.0))
    return out


def run(args: argparse.Namespace) -> int:
    """Run ``auvcas linearize``."""

    vehicle = vehicle_from_args(args)
    speeds = list(args.surge) if args.surge is not None else [vehicle.nominal_speed]
    check_speed_range(args, vehicle, speeds)
    at = args.at or ("point" if args.point is not None else "origin")
    if args.export is not None:
        from auvcas.export.statespace import EXPORT_SUFFIXES

        if len(speeds) != 1:
            raise ValueError("--export writes one plant: give one --surge speed")
        if not args.export.lower().endswith(EXPORT_SUFFIXES):
            raise ValueError(f"--export must end in .npz or .mat, got {args.export!r}")
    plants = linearizations(vehicle, speeds, at=at, point=args.point, method=args.method)
    records = [
        {
            "A": plant.A,
            "B": plant.B,
            "C": plant.C,
            "surge": plant.surge,
            "vehicle": vehicle.name,
            "point": list(plant.point),
            "at": at,
            "delta0": delta0,
            "method": plant.method,
            "eigenvalues": _eig_pairs(plant.A),
        }
        for plant, delta0 in plants
    ]
    if args.export is not None:
        from auvcas.export.statespace import write_statespace

        write_statespace(args.export, plants[0][0], vehicle=vehicle.name)
    if args.json:
        if len(records) == 1:
            print_json(records[0])
        else:
            print_json({"vehicle": vehicle.name, "plants": records})
        return 0
    for i, (rec, (plant, delta0)) in enumerate(zip(records, plants, strict=True)):
        if i:
            print()
        w0, q0, th0 = plant.point
        label = {"trim": "level-flight trim", "origin": "origin", "point": "given point"}[at]
        print(
            f"{vehicle.name} at surge U = {plant.surge:g} m/s, {label}: w0 = {w0:.4g} m/s, "
            f"q0 = {q0:.4g} rad/s, theta0 = {th0:.4g} rad"
            + (f", delta0 = {delta0:.4g} rad" if at == "trim" else "")
            + f"; method {plant.method}"
        )
        print("state x = (w [m/s], q [rad/s], theta [rad]); input delta [rad]; output theta [rad]")
        print(format_matrix("A", plant.A))
        print(format_matrix("B", plant.B))
        print(format_matrix("C", plant.C))
        print(f"open-loop eigenvalues of A [1/s]: {_fmt_eig(rec['eigenvalues'])}")
    if args.export is not None:
        print(f"wrote {args.export}")
    return 0
