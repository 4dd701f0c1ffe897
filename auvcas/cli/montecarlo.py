"""``auvcas montecarlo``: a seeded robustness campaign of sampled missions."""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

from auvcas.cli._common import add_scenario_argument, positive, print_json, vector3, whole_number
from auvcas.cli._realism_args import add_estimation_arguments, estimation_from_args
from auvcas.cli._vehicle_arg import (
    add_design_point_argument,
    add_vehicle_argument,
    design_point_from_args,
    vehicle_from_args,
)
from auvcas.core.names import CAMPAIGN_CONTROLLERS, DEFAULT_DT, MAX_RUNS, MAX_WORKERS

HELP = "Monte Carlo robustness campaign: sampled coefficients, signals and initial states"

#: Exit status of a campaign stopped by SIGINT/SIGTERM (finished chunks are kept).
EXIT_INTERRUPTED = 130


_runs = whole_number(1, MAX_RUNS)

_workers = whole_number(1, MAX_WORKERS)


_seed = whole_number(0)


def _spread(text: str) -> float:
    try:
        s = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 0.9], got {text!r}") from None
    if not 0 < s <= 0.9:  # also rejects NaN
        raise argparse.ArgumentTypeError(f"spread must be in (0, 0.9], got {text!r}")
    return s


def _dt(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not (v > 0 and v < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return v


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``montecarlo`` sub-command to ``sub``."""

    p = sub.add_parser(
        "montecarlo",
        help=HELP,
        description=(
            "Run N missions of a scenario with vehicle coefficients (mass and inertia "
            "included) each uniform within +/-SPREAD of the preset, a random amplitude and "
            "phase of omega(t), random Delta(t) = diag(sin(f_i t + phi_i)) and a random "
            "initial state (law: auvcas.campaign.draws), on batched generated C across threads "
            "or on a Dask cluster. The same --seed gives the same numbers whatever the "
            "workers and the engine."
        ),
    )
    add_scenario_argument(p, required=True)
    p.add_argument("--runs", type=_runs, required=True, metavar="N",
                   help=f"missions, 1 to {MAX_RUNS}")  # fmt: skip
    p.add_argument("--seed", type=_seed, default=0, metavar="K", help="campaign seed (0)")
    p.add_argument("--controller", choices=CAMPAIGN_CONTROLLERS, default=CAMPAIGN_CONTROLLERS[0],
                   help="hinf (fixed gain) or foftsmc (default hinf)")  # fmt: skip
    p.add_argument("--gain", type=vector3, default=None, metavar="k1,k2,k3",
                   help="H-inf gain (default: the scenario's LMI gain)")  # fmt: skip
    add_vehicle_argument(p)
    add_design_point_argument(p)
    p.add_argument("--spread", type=_spread, default=0.2,
                   help="relative half-width of the coefficient factors, in (0, 0.9] "
                   "(default 0.2)")  # fmt: skip
    p.add_argument("--dt", type=_dt, default=DEFAULT_DT, metavar="S",
                   help=f"RK4 step [s] (default {DEFAULT_DT:g})")  # fmt: skip
    p.add_argument("--duration", type=_dt, default=None, metavar="S",
                   help="mission length [s] (default 600)")  # fmt: skip
    p.add_argument("--workers", type=_workers, default=os.cpu_count() or 1, metavar="W",
                   help=f"threads, or LocalCluster processes with local-dask, 1 to "
                   f"{MAX_WORKERS} (default: the number of cores)")  # fmt: skip
    p.add_argument("--scheduler", default=None, metavar="ADDR|local-dask",
                   help="run on Dask: tcp://HOST:PORT of an existing scheduler, or local-dask "
                   "to start a LocalCluster (default: the in-process thread pool)")  # fmt: skip
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="write runs.csv, summary.json, histograms.png, envelope.png and "
                   "worst/ here, as one set swapped in whole (the finished chunks go to "
                   "DIR/chunks); DIR must be new, empty or an earlier auvcas set, of this "
                   "user, without links; it is locked against a second run")  # fmt: skip
    p.add_argument("--resume", action="store_true",
                   help="complete the interrupted campaign in --out DIR")  # fmt: skip
    p.add_argument("--faults", choices=("random",), default=None,
                   help="random: one stern fault per run (kind loe/stuck/hardover, time "
                   "U[50, 550] s, lambda U[0.3, 1], hard-over side +-1) and the mission "
                   "success rate (|depth error| <= 0.5 m outside the 100 s after each step, "
                   "or a safe abort) of hinf, hinf-reliable, hinf-ftc, foftsmc and pid; "
                   "needs --ftc FILE; runs on the Python sampled-data loop (10 Hz, noise), "
                   "not the batched C engine, which has no detector")  # fmt: skip
    p.add_argument("--ftc", type=Path, default=None, metavar="FILE",
                   help="with --faults: the FTC design of 'auvcas ftc'")  # fmt: skip
    p.add_argument("--json", action="store_true", help="print summary.json")
    add_estimation_arguments(p)
    p.add_argument(
        "--control-rate", type=positive, default=None, metavar="HZ",
        help="with --estimator: control rate of the sampled loop (default 10 Hz)",
    )  # fmt: skip
    p.set_defaults(func=run)


def _check_writable(folder: Path) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".auvcas-probe-"):
            pass
    except OSError as exc:
        raise ValueError(f"--out {folder} is not writable ({exc.strerror or exc})") from None


class _Progress:
    """tqdm bar (runs/s, ETA) when stdout is a terminal; else nothing until the end."""

    def __init__(self, total: int) -> None:
        self.bar = None
        if sys.stdout.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="run", file=sys.stderr, smoothing=0.1)
        self.n = 0

    def __call__(self, done: int, total: int) -> None:
        if self.bar is not None:
            self.bar.update(done - self.n)
        self.n = done

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run(args: argparse.Namespace) -> int:
    """Run ``auvcas montecarlo``."""
    from auvcas.campaign.report import write_campaign

    if args.faults is not None or args.ftc is not None:
        return _run_faults(args)
    if args.resume and args.out is None:
        raise ValueError("--resume needs --out DIR (the folder of the interrupted campaign)")
    if args.gain is not None and args.controller != "hinf":
        raise ValueError(f"--gain applies to --controller hinf only, not {args.controller!r}")
    if args.estimator != "none" or args.sensors is not None:
        from auvcas.campaign.montecarlo import CampaignSpec

        vehicle = vehicle_from_args(args)
        spec = CampaignSpec(
            scenario=args.scenario, runs=args.runs, seed=args.seed, controller=args.controller,
            vehicle=vehicle, spread=args.spread, dt=args.dt,
            duration=args.duration, gain=None if args.gain is None else tuple(args.gain),
            design_point=design_point_from_args(args, vehicle),
        )  # fmt: skip
        return _run_estimated(args, spec)
    if args.control_rate is not None:
        raise ValueError("--control-rate goes with --estimator (the C campaign runs the "
                         "continuous loop)")  # fmt: skip
    from auvcas.campaign.engines import KEEP
    from auvcas.core._io import check_output_folder, output_lock

    if args.out is None:
        res = _campaign(args)
        if res is None:
            return EXIT_INTERRUPTED
    else:
        if os.path.lexists(args.out):  # links and user files first: never probe through one
            check_output_folder(args.out, KEEP)
        _check_writable(args.out)
        check_output_folder(args.out, KEEP)  # before any long work
        with output_lock(args.out):  # a second campaign into DIR is refused
            res = _campaign(args)
            if res is None:
                return EXIT_INTERRUPTED
            write_campaign(res, args.out)
    summary = res.summary()
    if args.json:
        print_json(summary)
        return 0
    spec = res.plan.spec
    line = (
        f"montecarlo: {spec.runs} runs of {spec.scenario}/{spec.controller} in "
        f"{res.wall_s:.2f} s ({res.runs_per_s:.0f} runs/s, {res.engine}, {res.workers} "
        f"workers): {summary['unsettled']} unsettled, {summary['unbounded']} unbounded, "
        f"{summary['diverged']} diverged"
    )
    print(line)
    st = summary["metrics"]["settling_time_s"]
    if st["n"]:
        print(f"settling time [s]: p5 {st['p5']:.2f}, p50 {st['p50']:.2f}, "
              f"p95 {st['p95']:.2f}, max {st['max']:.2f}")  # fmt: skip
    err = summary["metrics"]["max_depth_error_m"]
    if err["n"]:
        print(f"max depth error [m]: p50 {err['p50']:.3f}, p95 {err['p95']:.3f}, "
              f"max {err['max']:.3f}")  # fmt: skip
    if args.out is not None:
        print(f"wrote {args.out}")
    return 0


def _campaign(args: argparse.Namespace):
    """Plan and run the campaign of ``args``; None if SIGINT/SIGTERM stopped it."""
    from auvcas.campaign.montecarlo import (
        CampaignInterrupted,
        CampaignSpec,
        connect,
        plan_campaign,
        run_campaign,
        stop_on_signals,
    )

    vehicle = vehicle_from_args(args)
    spec = CampaignSpec(
        scenario=args.scenario, runs=args.runs, seed=args.seed, controller=args.controller,
        vehicle=vehicle, spread=args.spread, dt=args.dt,
        duration=args.duration, gain=None if args.gain is None else tuple(args.gain),
        design_point=design_point_from_args(args, vehicle),
    )  # fmt: skip
    client = cluster = None
    if args.scheduler is not None:
        client, cluster = connect(args.scheduler, args.workers)  # unreachable: exit 2
    plan = plan_campaign(spec)
    bar = _Progress(spec.runs)
    try:
        with stop_on_signals() as stop:
            return run_campaign(plan, workers=args.workers, client=client, out=args.out,
                                resume=args.resume, progress=bar, stop=stop)  # fmt: skip
    except CampaignInterrupted as exc:
        bar.close()
        print(f"auvcas montecarlo: {exc}", file=sys.stderr)
        return None
    finally:
        bar.close()
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()


def _run_estimated(args: argparse.Namespace, spec) -> int:
    """``--estimator``: every draw on the Python sampled path (the C engines have none)."""
    from auvcas.campaign.estimated import run_estimated_campaign
    from auvcas.campaign.montecarlo import plan_campaign
    from auvcas.sim.estimated import estimator_design
    from auvcas.sim.sampled import Realism

    if args.scheduler is not None or args.resume:
        raise ValueError("--estimator runs on local worker processes: no --scheduler, --resume")
    rate = 10.0 if args.control_rate is None else args.control_rate
    est = estimation_from_args(args, Realism(control_rate=rate))
    plan = plan_campaign(spec)
    estimator_design(plan.base, est, rate)  # refuses an unobservable set before any run
    bar = _Progress(spec.runs)
    on_run = None
    if args.out is not None:  # each run appended as it finishes: a long campaign shows progress
        args.out.mkdir(parents=True, exist_ok=True)
        partial = args.out / "runs.partial.csv"
        partial.write_text("index,status,sse_pct,settling_s\n")

        def on_run(r) -> None:
            with partial.open("a") as fh:
                fh.write(f"{r.index},{r.status},{r.sse_pct:.6g},{r.settling_s:.6g}\n")

    try:
        res = run_estimated_campaign(plan, est, rate, workers=args.workers, progress=bar,
                                     on_run=on_run)  # fmt: skip
    finally:
        bar.close()
    summary = res.summary()
    summary.update({
        "scenario": spec.scenario, "vehicle": plan.base.vehicle.name, "spread": spec.spread,
        "seed": spec.seed, "surge": plan.base.surge,
    })  # fmt: skip
    if args.out is not None:
        from auvcas.core._io import atomic_write_text, dumps

        args.out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(args.out / "summary.json", dumps(summary) + "\n")
        rows = ["index,status,sse_pct,settling_s"]
        rows += [f"{r.index},{r.status},{r.sse_pct:.6g},{r.settling_s:.6g}" for r in res.runs]
        atomic_write_text(args.out / "runs.csv", "\n".join(rows) + "\n")
    if args.json:
        print_json(summary)
        return 0
    print(
        f"montecarlo: {spec.runs} runs of {spec.scenario} (vehicle {plan.base.vehicle.name}, "
        f"U = {plan.base.surge:g} m/s, spread +-{100 * spec.spread:g} %), {est.describe()} at "
        f"{rate:g} Hz (Python sampled path, rk4): {summary['settled']} settled "
        f"({100 * summary['settled_fraction']:.1f} %); worst-step SSE [% of step] p50 "
        f"{summary['sse_pct_p50']:.3g}, p95 {summary['sse_pct_p95']:.3g}, max "
        f"{summary['sse_pct_max']:.3g}; status {summary['status_counts']}"
    )


def _run_faults(args: argparse.Namespace) -> int:
    """``--faults random``: mission success per controller on the Python sampled loop."""
    import dataclasses
    import json

    from auvcas.campaign.fault_campaign import fault_campaign
    from auvcas.core._io import write_json
    from auvcas.faults.ftc import FTCDesign
    from auvcas.sim.scenarios import scenario

    if args.faults is None or args.ftc is None:
        raise ValueError("--faults random and --ftc FILE go together")
    if args.resume or args.scheduler is not None:
        raise ValueError("--faults runs in this process: no --resume or --scheduler")
    try:
        design = FTCDesign.from_dict(json.loads(args.ftc.read_text()))
    except (OSError, json.JSONDecodeError, ValueError) as exc:
        raise ValueError(f"--ftc {args.ftc}: {exc}") from None
    vehicle = vehicle_from_args(args)
    sc = scenario(
        args.scenario,
        vehicle=vehicle,
        surge=vehicle.nominal_speed,
        design_point=design_point_from_args(args, vehicle),
    )
    if design.vehicle != vehicle.name or design.surge != sc.surge:
        raise ValueError(f"--ftc {args.ftc} is for {design.vehicle} at {design.surge:g} m/s")
    if args.duration is not None:
        sc = dataclasses.replace(sc, duration=args.duration)
    from auvcas.campaign.draws import DrawLaw

    camp = fault_campaign(
        sc,
        runs=args.runs,
        seed=args.seed,
        reliable_gain=design.reliable_gain,
        detector=design.detector,
        draw_law=DrawLaw(spread=args.spread),
    )
    out = camp.to_dict()
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        write_json(args.out / "faults.json", out)
    if args.json:
        print_json({k: v for k, v in out.items() if k != "records"})
        return 0
    print(f"montecarlo --faults random: {args.runs} runs, vehicle {vehicle.name} at "
          f"{sc.surge:g} m/s, scenario {sc.name} (Python sampled loop, 10 Hz, noise)")  # fmt: skip
    for c, rate in out["success_rate"].items():
        print(f"  {c:<14} mission success {100 * rate:5.1f} %")
    if args.out is not None:
        print(f"wrote {args.out / 'faults.json'}")
    return 0
