"""Run one mission on every simulation backend: largest differences and wall-clock times.

Usage: ``python scripts/compare_backends.py [--out DIR] [--scenario perturbed]
[--surge U] [--duration S] [--dt S] [--repeats N]``.  Calls
:func:`auvcas.bench.backends.compare_backends` (no logic here), prints its table and writes
``compare_backends.json`` (timings, differences, final states) and ``compare_backends.png``
(depth, stern angle and pitch of each backend) into DIR (default ``auvcas-explore``).
"""

from __future__ import annotations

from pathlib import Path

import auvcas
from auvcas.bench import backends as bench
from auvcas.cli import ArgumentParser
from auvcas.core.names import ScenarioName
from auvcas.sim import plotting


def main(argv: list[str] | None = None) -> int:
    """Parse arguments, run the comparison, print the table and write the files."""
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out", type=Path, default=Path("auvcas-explore"), metavar="DIR", help="output folder"
    )
    parser.add_argument("--scenario", choices=[str(n) for n in ScenarioName], default="perturbed")
    parser.add_argument("--surge", type=float, default=2.0, help="surge speed U [m/s]")
    parser.add_argument(
        "--duration", type=float, default=600.0, help="mission length [s] (default 600)"
    )
    parser.add_argument("--dt", type=float, default=0.01, help="time step [s] (default 0.01)")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs after the first")
    args = parser.parse_args(argv)
    try:
        sc = auvcas.scenario(args.scenario, surge=args.surge)
        comparison = bench.compare_backends(
            sc, dt=args.dt, duration=args.duration, repeats=args.repeats
        )
    except ValueError as exc:
        parser.error(str(exc))
    args.out.mkdir(parents=True, exist_ok=True)
    auvcas.write_json(args.out / "compare_backends.json", comparison.to_dict())
    fig = plotting.plot_depth_stern_pitch(comparison.results, stern_limit=sc.vehicle.stern_limit)
    plotting.save_figure(fig, args.out / "compare_backends.png")
    print(
        f"{comparison.scenario} mission, U = {comparison.surge:g} m/s, "
        f"{comparison.duration:g} s, dt = {comparison.dt:g} s, gain K = {auvcas.resolve_gain(sc)}"
    )
    print(comparison.table())
    print(f"wrote compare_backends.json, compare_backends.png to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
