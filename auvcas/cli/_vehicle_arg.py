"""The ``--vehicle NAME|FILE.toml`` option shared by the sub-commands that take a vehicle."""

from __future__ import annotations

import argparse

from auvcas.vehicle import Vehicle
from auvcas.vehicle_file import get_vehicle
from auvcas.vehicles import PRESETS

__all__ = ["add_vehicle_argument", "vehicle_from_args", "vehicle_type"]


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
