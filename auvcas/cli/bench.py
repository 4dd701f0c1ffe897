"""``auvcas bench``: median seconds per 600-s mission for each backend and a SciPy reference."""

from __future__ import annotations

import argparse
import sys
import time

from auvcas.cli._common import print_json, whole_number
from auvcas.core.names import DEFAULT_DT, MAX_RUNS, MISSION_DURATION

HELP = "benchmark the simulation backends against a plain scipy solve_ivp implementation"


#: Most repeats of one benchmark (a 600-s mission each; medians settle long before).
MAX_REPEATS = 1000

_count = whole_number(1, MAX_REPEATS)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``bench`` sub-command to ``sub``."""
    p = sub.add_parser(
        "bench",
        help=HELP,
        description=(
            f"Time a {MISSION_DURATION:g}-s perturbed mission (dt = {DEFAULT_DT:g} s, paper Case-2 "
            "gain) on the c, rk4 and "
            "cvodes backends and with scipy.integrate.solve_ivp (RK45, rtol 1e-6) on a plain "
            "numpy right-hand side; report medians, speed-ups, the one-off C compile time and "
            "the time a fresh process needs to load the library from a warm cache."
        ),
    )
    p.add_argument("--repeats", type=_count, default=5,
                   help=f"runs of rk4/cvodes/scipy, 1 to {MAX_REPEATS} (5)")  # fmt: skip
    p.add_argument("--c-repeats", type=_count, default=21,
                   help=f"runs of the c backend, 1 to {MAX_REPEATS} (21)")  # fmt: skip
    p.add_argument(
        "--no-lmi", action="store_true", help="skip the LMI solve timings (Theorems 2-4)"
    )
    p.add_argument(
        "--no-schedule",
        action="store_true",
        help="skip the gain-schedule timings (26-point grid with certificates and dense check; "
        "polytopic design)",
    )
    p.add_argument(
        "--montecarlo",
        type=whole_number(1, MAX_RUNS),
        nargs="?",
        const=1000,
        default=None,
        metavar="RUNS",
        help="benchmark Monte Carlo campaigns instead (default 1000 runs): missions/s per "
        "core, 1->2 worker speed-up, Dask LocalCluster overhead, ratio to solve_ivp",
    )
    p.add_argument(
        "--against",
        metavar="DIR",
        default=None,
        help="A/B instead: time the c backend of this checkout and of the one in DIR (its "
        "repository root, e.g. made by 'git worktree add DIR <rev>'), alternating fresh "
        "processes --repeats times with --c-repeats missions each; prints both medians "
        "and new/old",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``auvcas bench``."""
    from auvcas.bench.backends import run_benchmark
    from auvcas.bench.schedule import time_schedule

    if args.montecarlo is not None:
        return _montecarlo(args)
    if args.against is not None:
        return _against(args)

    t0 = time.perf_counter()

    def say(msg: str) -> None:  # progress on stderr, so that --json stays one object
        print(f"[{time.perf_counter() - t0:5.1f} s] {msg}", file=sys.stderr, flush=True)

    say("timing the backends on the 600-s perturbed mission")
    res = run_benchmark(repeats=args.repeats, c_repeats=args.c_repeats, progress=say)
    if not args.no_lmi:
        say("timing the LMI solves")
    lmi = [] if args.no_lmi else _lmi_timings()
    sched = None
    if not args.no_schedule:
        say("timing the 26-point gain schedule and the polytopic design")
        sched = time_schedule()
    if args.json:
        extra = {"schedule": None if sched is None else sched.to_dict()}
        print_json({**res.to_dict(), "lmi": [t.to_dict() for t in lmi], **extra})
        return 0
    print(f"median seconds per {MISSION_DURATION:g}-s mission (dt = {DEFAULT_DT:g} s):")
    for k, v in res.seconds.items():
        ratio = "" if k == "scipy" else f"   scipy/{k} = {res.seconds['scipy'] / v:8.1f}x"
        print(f"  {k:<7}{v * 1e3:10.2f} ms{ratio}")
    print(f"one-off C compile: {res.compile_s:.2f} s")
    print(
        f"fresh process, warm cache: library ready in {res.cache_hit_s * 1e3:.1f} ms "
        f"(whole process {res.cache_hit_process_s:.2f} s)"
    )
    print(f"max |z_c - z_scipy| = {res.max_depth_diff_scipy_m:.2e} m")
    if lmi:
        print("LMI solves (first solve builds the cvxpy problem; re-solves at other surge speeds):")
        for t in lmi:
            print(
                f"  {t.name:<28} first {t.first_solve_s * 1e3:7.1f} ms   "
                f"median re-solve {t.median_resolve_s * 1e3:6.1f} ms"
            )
    if sched is not None:
        print(
            f"gain schedule ({sched.scenario}, {sched.points} points, {sched.dense_points} "
            f"dense-check points, every certificate): grid cold {sched.grid_cold_s:.2f} s, "
            f"warm {sched.grid_warm_s:.2f} s; polytopic cold {sched.polytopic_cold_s:.2f} s, "
            f"warm {sched.polytopic_warm_s:.2f} s"
        )
    return 0


def _against(args: argparse.Namespace) -> int:
    from auvcas.bench.ab import ab_c_backend

    def say(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    r = ab_c_backend(args.against, rounds=args.repeats, runs=args.c_repeats, progress=say)
    if args.json:
        print_json(r.to_dict())
        return 0
    d = r.to_dict()
    print(f"c backend, 600-s perturbed mission, median of {args.repeats} alternating rounds "
          f"of {r.runs} missions:")  # fmt: skip
    print(f"  this  {d['this_median_s'] * 1e3:8.2f} ms   ({r.this})")
    print(f"  other {d['other_median_s'] * 1e3:8.2f} ms   ({r.other})")
    print(f"  this/other = {r.ratio:.3f}; final depth {r.z_end_this:.9f} vs {r.z_end_other:.9f} m")
    return 0


def _lmi_timings() -> list:

    from auvcas.bench.lmi import time_solves

    return time_solves()


def _montecarlo(args: argparse.Namespace) -> int:

    from auvcas.bench.montecarlo import run_montecarlo_benchmark

    r = run_montecarlo_benchmark(runs=args.montecarlo, repeats=min(args.repeats, 3))
    if args.json:
        print_json(r.to_dict())
        return 0
    print(f"Monte Carlo, uncertain scenario, H-inf, {MISSION_DURATION:g}-s missions, "
          f"dt = {DEFAULT_DT:g} s "
          f"(medians of {r.repeats}):")  # fmt: skip
    print(f"  {r.runs} runs on 2 threads: {r.campaign_s:.2f} s ({r.runs / r.campaign_s:.0f} "
          "missions/s)")  # fmt: skip
    print(f"  1 thread: {r.missions_per_s_1:.0f} missions/s per core, "
          f"{r.cpu_ms_per_mission:.2f} ms CPU per mission")  # fmt: skip
    print(f"  per lane-step: {r.ns_per_lane_step:.0f} ns CPU = {r.cycles_per_lane_step:.0f} "
          f"cycles at the calibrated {r.clock_hz / 1e9:.2f} GHz ({r.cpu})")  # fmt: skip
    print(f"  2 threads: {r.missions_per_s_2:.0f} missions/s, speed-up {r.speedup_2:.2f}x")
    print(f"  Dask LocalCluster (2 processes): start {r.dask_start_s:.2f} s; {r.small} runs "
          f"in {r.dask_campaign_s:.2f} s vs {r.threads_campaign_s:.2f} s on threads")  # fmt: skip
    print(f"  solve_ivp loop: {r.scipy_s_per_mission:.2f} s per mission, "
          f"{r.scipy_ratio:.0f}x the batch on one core")  # fmt: skip
    return 0
