"""Command-line front of auvcas: ``auvcas <command> ...``.

Each sub-command lives in its own small module with ``register(subparsers)`` and
``run(args) -> int``; this module only wires them and maps errors to exit codes:
bad arguments or values -> exit 2 with a one-line message; domain failures
(:class:`auvcas.core.errors.AuvcasError`, e.g. an infeasible LMI) -> exit 1 with
``error: ...``; SIGTERM -> one line, exit 143 (SIGINT: 130); never a traceback.
"""

from __future__ import annotations

import argparse
import difflib
import importlib
import os
import signal
import sys
import threading
import warnings
from collections.abc import Sequence

from auvcas import __version__
from auvcas.cli._common import ArgumentParser, positive
from auvcas.core import _io
from auvcas.core.errors import AuvcasError

__all__ = ["COMMANDS", "ArgumentParser", "build_parser", "main", "positive"]

#: Sub-command modules, in the order ``--help`` lists them.
COMMANDS: tuple[str, ...] = (
    "reproduce",
    "linearize",
    "trim",
    "design",
    "ftc",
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


def _unrecognized(parser: ArgumentParser, args, extra: list[str]) -> str:
    """argparse's 'unrecognized arguments' message, with a did-you-mean for options."""
    options: list[str] = []
    for action in parser._actions:
        options += action.option_strings
        if isinstance(action, argparse._SubParsersAction) and getattr(args, "command", None):
            sub = action.choices[args.command]
            options += [s for a in sub._actions for s in a.option_strings]
    msg = f"unrecognized arguments: {' '.join(extra)}"
    for word in extra:
        if word.startswith("--"):
            near = difflib.get_close_matches(word.split("=")[0], options, n=1, cutoff=0.6)
            if near:
                return f"{msg} (did you mean {near[0]}?)"
    return msg


def _one_line_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings during a command: one ``warning: ...`` line on stderr, no source line."""
    print(f"warning: {' '.join(str(message).split())}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``auvcas`` console script; returns the exit status."""

    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:
        parser.error(_unrecognized(parser, args, extra))
    warnings.showwarning = _one_line_warning
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 2
    prog = f"auvcas {args.command}"
    if sys.stdout is None or getattr(sys.stdout, "closed", False):
        print(f"{prog}: error: standard output is closed", file=sys.stderr)
        return 2
    old_term = _terminate_by_exception()
    try:
        rc = int(args.func(args) or 0)
        sys.stdout.flush()
        return rc
    except _io.Terminated as exc:
        print(f"{prog}: terminated by signal {exc.signum}; no partial output kept",
              file=sys.stderr)  # fmt: skip
        return 128 + exc.signum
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
    finally:
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)


def _terminate_by_exception():
    """Make SIGTERM raise :class:`auvcas.core._io.Terminated` in the main thread (so that
    output sets are cleaned up and the exit is one line, status 143); returns the old
    handler, or None off the main thread."""
    if threading.current_thread() is not threading.main_thread():
        return None
    return signal.signal(signal.SIGTERM, _io.raise_terminated)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
