"""``auvcas vehicles``: the vehicle presets and their key numbers; the annotated file template."""

from __future__ import annotations

import argparse

from auvcas.cli._common import print_json
from auvcas.cli._vehicle_arg import vehicle_type
from auvcas.model.presets import PRESETS, preset_summary
from auvcas.model.vehicle_file import template

HELP = "list the vehicle presets (mass, speeds, stern limit, open-loop eigenvalues, trim)"


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``vehicles`` sub-command to ``sub``."""
    p = sub.add_parser(
        "vehicles",
        help=HELP,
        description=(
            "List the vehicle presets usable with --vehicle NAME, with their key numbers: "
            "mass, net weight W - B, speed range, stern limit, the open-loop eigenvalues of "
            "the (w, q, theta) Jacobian at nominal speed (at the origin and about the "
            "level-flight trim) and the trim itself. --vehicle FILE.toml summarises your own "
            "vehicle file the same way. --template prints an annotated TOML "
            "vehicle file (REMUS 100 values, units and sources) to copy and edit."
        ),
    )
    group = p.add_mutually_exclusive_group()
    p.add_argument(
        "--vehicle",
        type=vehicle_type,
        default=None,
        metavar="NAME|FILE.toml",
        help="summarise this vehicle only (a preset or your TOML vehicle file)",
    )
    group.add_argument("--json", action="store_true", help="print one JSON object")
    group.add_argument(
        "--template", action="store_true", help="print an annotated TOML vehicle file"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``auvcas vehicles``."""

    if args.template:
        if args.vehicle is not None:
            raise ValueError("--template prints the file template; drop --vehicle")
        print(template(), end="")
        return 0
    if args.vehicle is not None:
        summary = preset_summary(args.vehicle)
        if args.json:
            print_json({"vehicle": summary})
            return 0
        summaries = {args.vehicle.name: summary}
    else:
        summaries = {name: preset_summary(factory()) for name, factory in PRESETS.items()}
        if args.json:
            print_json({"presets": summaries})
            return 0
    for name, s in summaries.items():
        lo, hi = s["speed_range"]
        print(f"{name}: {s['source']}")
        print(
            f"  mass {s['mass']:.4g} kg, I_y {s['inertia_y']:.4g} kg m^2, W - B "
            f"{s['net_weight']:.4g} N, speeds {lo:g}-{hi:g} m/s (nominal "
            f"{s['nominal_speed']:g}), stern limit {s['stern_limit_deg']:.3g} deg"
        )
        print(f"  open-loop eigenvalues at the origin [1/s]: {_eig(s['eigenvalues_origin'])}")
        tr = s["trim"]
        if tr is None:
            print("  no level-flight trim within the stern limit at nominal speed")
        else:
            print(
                f"  level trim: w {tr['w']:.4g} m/s, theta {tr['theta']:.4g} rad, delta "
                f"{tr['delta']:.4g} rad; eigenvalues about it: {_eig(tr['eigenvalues'])}"
            )
    return 0


def _eig(pairs: list[list[float]]) -> str:
    out = []
    for re, im in pairs:
        out.append(f"{re:.4g}" if im == 0 else f"{re:.4g}{im:+.4g}j")
    return ", ".join(out)
