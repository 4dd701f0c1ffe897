"""Time the LMI solves: first solve and DPP re-solves at other surge speeds (no logic here).

Usage: ``python scripts/lmi_timing.py [--out DIR] [--surges 2,1,1.5,...]``.  Prints one line
per theorem with the first-solve time and the medians of the re-solves; with ``--out``
also writes ``lmi_timing.json``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import auvcas
from auvcas.bench.lmi import time_solves


def main(argv: list[str] | None = None) -> int:
    """Parse arguments, time the solves, print and optionally write the results."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None, help="folder for lmi_timing.json")
    parser.add_argument(
        "--surges",
        default="2,1,1.5,2.5,3,1.25,1.75,2.25",
        help="comma-separated surge speeds [m/s]; the first is the cold solve",
    )
    args = parser.parse_args(argv)
    surges = [float(s) for s in args.surges.split(",")]
    timings = time_solves(surges)
    print(
        f"{'problem':<12} {'first solve [s]':>16} {'median re-solve [s]':>20} "
        f"{'median re-call [s]':>19}"
    )
    for t in timings:
        print(
            f"{t.name:<12} {t.first_solve_s:16.4f} {t.median_resolve_s:20.4f} "
            f"{t.median_recall_s:19.4f}"
        )
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        auvcas.write_json(args.out / "lmi_timing.json", [t.to_dict() for t in timings])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
