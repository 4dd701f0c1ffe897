"""Command-line front of auvcas: ``auvcas <command> ...``.

Each sub-command lives in its own small module with ``register(subparsers)`` and
``run(args) -> int``; this module only wires them and maps errors to exit codes:
bad arguments or values -> exit 2 with a one-line message; domain failures
(:class:`auvcas.core.errors.AuvcasError`, e.g. an infeasible LMI) -> exit 1 with
``error: ...``; never a traceback.
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Sequence

from auvcas import __version__
from auvcas.cli._common import ArgumentParser, positive
from auvcas.core.errors import AuvcasError

__all__ = ["COMMANDS", "ArgumentParser", "build_parser", "main", "positive"]

#: Sub-command modules, in the order ``--help`` lists them.
COMMANDS: tuple[str, ...] = (
    "reproduce",
    "linearize",
    "trim",
    "design",
    "schedule",
    "simulate",
    "codegen",
    "bench",
    "vehicles",
    "montecarlo",
    "log",
    "identify",
)


def build_parser() -> ArgumentParser:
    """Build the top-level parser with every available sub-command."""

    parser = ArgumentParser(
        prog="auvcas",
        description=(
            "auvcas: robust H-infinity depth control of an AUV in the diving plane "
            "(backstepping guidance + LMI state feedback), reproduced from the paper."
        ),
        epilog="How auvcas reads the paper: docs/paper-reading.md in the repository.",
    )
    parser.add_argument("--version", action="version", version=f"auvcas {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="<command>", parser_class=ArgumentParser)
    for name in COMMANDS:
        importlib.import_module(f"auvcas.cli.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``auvcas`` console script; returns the exit status."""

    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 2
    prog = f"auvcas {args.command}"
    if sys.stdout is None or getattr(sys.stdout, "closed", False):
        print(f"{prog}: error: standard output is closed", file=sys.stderr)
        return 2
    try:
        rc = int(args.func(args) or 0)
        sys.stdout.flush()
        return rc
    except BrokenPipeError:
        # the reader went away (e.g. `auvcas ... --json | head -c1`): stop quietly, and keep
        # Python from complaining again when it flushes stdout at exit
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    except AuvcasError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except ValueError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
