"""The ``--vehicle NAME|FILE.toml`` option shared by the sub-commands that take a vehicle."""

from __future__ import annotations

import argparse

from auvcas.model.presets import PRESETS
from auvcas.model.vehicle import Vehicle
from auvcas.model.vehicle_file import get_vehicle

__all__ = [
    "add_design_point_argument",
    "add_extrapolation_argument",
    "check_speed_range",
    "add_vehicle_argument",
    "design_point_from_args",
    "vehicle_from_args",
    "vehicle_type",
]


def vehicle_type(text: str) -> Vehicle:
    """argparse type: a preset name (``paper``, ``remus100``) or a TOML vehicle file.

    A bad value becomes an ``argparse.ArgumentTypeError``, so the command exits with
    status 2 and one line naming the file, the field and what is wrong.
    """

    try:
        return get_vehicle(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(" ".join(str(exc).split())) from None


def add_vehicle_argument(parser: argparse.ArgumentParser, default: str = "paper") -> None:
    """Add ``--vehicle NAME|FILE.toml`` to ``parser`` (default: the ``default`` preset)."""

    parser.add_argument(
        "--vehicle",
        type=vehicle_type,
        default=None,
        metavar="NAME|FILE.toml",
        help=(
            f"vehicle: a preset ({', '.join(PRESETS)}) or a TOML vehicle file "
            f"(see 'auvcas vehicles --template'); default {default}"
        ),
    )
    parser.set_defaults(_vehicle_default=default)


def vehicle_from_args(args: argparse.Namespace) -> Vehicle:
    """The vehicle chosen with ``--vehicle`` (the parser's default preset if none)."""
    if getattr(args, "vehicle", None) is not None:
        return args.vehicle

    return PRESETS[getattr(args, "_vehicle_default", "paper")]()


def add_design_point_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--design-point auto|origin|trim`` (where the H-inf law regulates)."""
    parser.add_argument(
        "--design-point",
        choices=("auto", "origin", "trim"),
        default="auto",
        help=(
            "where the H-inf design plant and law are taken: 'origin' (the paper's law), "
            "'trim' (the vehicle's level-flight trim at the design speed, so that a buoyant "
            "or bottom-heavy vehicle such as remus100 can hold depth; docs/paper-reading.md "
            "section 3), or 'auto' (default): origin for the paper vehicle (by its coefficients), "
            "trim otherwise"
        ),
    )


def design_point_from_args(args: argparse.Namespace, vehicle: Vehicle) -> str | None:
    """``Scenario.design_point`` of ``--design-point`` for ``vehicle`` (None: the origin)."""
    from auvcas.sim.scenarios import resolve_design_point

    return resolve_design_point(getattr(args, "design_point", "auto"), vehicle)


def add_extrapolation_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--allow-extrapolation``: accept speeds outside the vehicle's ``speed_range``."""
    parser.add_argument(
        "--allow-extrapolation",
        action="store_true",
        help="accept surge speeds outside the vehicle's speed_range (its coefficients are "
        "only valid inside it)",
    )


def check_speed_range(
    args: argparse.Namespace, vehicle: Vehicle, speeds, option: str = "--surge"
) -> None:
    """Refuse a speed outside ``vehicle.speed_range`` unless ``--allow-extrapolation``.

    Raises
    ------
    ValueError
        One line naming the option, the speed, the vehicle and its range (exit 2).
    """
    if getattr(args, "allow_extrapolation", False):
        return
    lo, hi = vehicle.speed_range
    for U in speeds:
        if not lo <= U <= hi:
            raise ValueError(
                f"{option}: {U:g} m/s is outside the speed range {lo:g}-{hi:g} m/s of vehicle "
                f"{vehicle.name} (its coefficients hold there); give --allow-extrapolation to "
                "run it anyway"
            )
