"""``auvcas codegen``: write the closed loop as C with a Makefile and a standalone mission."""

from __future__ import annotations

import argparse
from pathlib import Path

from auvcas.cli._common import (
    bounded,
    finite_pair_list,
    positive,
    print_json,
    speed_profile,
    vector3,
)
from auvcas.cli._vehicle_arg import (
    add_extrapolation_argument,
    add_vehicle_argument,
    check_speed_range,
    vehicle_from_args,
)
from auvcas.core._io import prepare_dir
from auvcas.core.names import CONTROL_RATE_RANGE_HZ, DEFAULT_DT

HELP = "write C sources of the dynamics and the closed-loop step, a Makefile and mission.c"


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``codegen`` sub-command to ``sub``."""
    p = sub.add_parser(
        "codegen",
        help=HELP,
        description=(
            "Generate C (CasADi) of the diving-plane dynamics and of the closed-loop RK4 step, "
            "a mission loop, mission.c and a Makefile into DIR. 'make -C DIR' builds "
            "DIR/mission, which runs the nominal mission (same gain, dt and horizon as "
            "'auvcas simulate --scenario nominal --backend rk4') and prints the final state "
            "'w q theta z' as its last line."
        ),
        epilog="A negative first gain entry is written --gain=-3.04,23.5,15.3.",
    )
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    p.add_argument(
        "--gain",
        type=vector3,
        default=None,
        metavar="k1,k2,k3",
        help="gain K of the mission (default: the nominal scenario's LMI gain)",
    )
    p.add_argument(
        "--dt", type=positive, default=0.01, metavar="S", help="time step [s] (default 0.01)"
    )
    add_vehicle_argument(p)
    add_extrapolation_argument(p)
    p.add_argument(
        "--speed-profile",
        type=speed_profile,
        default=None,
        metavar="t:U,...",
        help="surge speed U(t) of the mission, knots t [s]:U [m/s] (default constant 2 m/s)",
    )
    p.add_argument(
        "--schedule",
        type=finite_pair_list("auvcas.design.schedule:load_schedule"),
        default=None,
        metavar="FILE",
        help="gain schedule (schedule.json): the mission evaluates K(U(t)) from its table, "
        "which is data in mission.c (the speed profile must stay in its range)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    # the embeddable C99 controller
    p.add_argument(
        "--controller-only",
        action="store_true",
        help="write only the embeddable C99 H-inf controller (guidance included) with a "
        "Makefile whose 'make test' checks it against vectors.csv from auvcas's sampled-data "
        "controller to 1e-12 rad; with --schedule the gain K(U) is a const table evaluated "
        "at the measured surge speed (linear between the speeds, clamped at the ends)",
    )
    p.add_argument(
        "--rate", type=bounded(*CONTROL_RATE_RANGE_HZ, "Hz"), default=None, metavar="HZ",
        help="control rate f_s [Hz] of --controller-only (required there)",
    )  # fmt: skip
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``auvcas codegen``."""
    from auvcas.control.scheduled_hinf import ScheduledHinf
    from auvcas.design.schedule import verify_schedule
    from auvcas.export.mission import write_mission_project
    from auvcas.sim.closed_loop import check_steps
    from auvcas.sim.scenarios import scenario

    if args.controller_only or args.rate is not None:
        return _controller_only(args)
    vehicle = vehicle_from_args(args)
    overrides: dict = {"vehicle": vehicle, "surge": vehicle.nominal_speed}
    if args.gain is not None:
        overrides["gain"] = args.gain
    if args.speed_profile is not None:
        check_speed_range(args, vehicle, args.speed_profile.speeds, "--speed-profile")
        overrides["speed"] = args.speed_profile
    sc = scenario("nominal", **overrides)
    controller = None
    if args.schedule is not None:
        if args.gain is not None:
            raise ValueError("--gain and --schedule exclude each other")
        verify_schedule(args.schedule, vehicle)  # re-run the file's certificate on this vehicle
        (lo, hi), (ulo, uhi) = args.schedule.range, sc.profile.range
        if ulo < lo or uhi > hi:
            raise ValueError(f"speed [{ulo:g}, {uhi:g}] m/s leaves the schedule's [{lo:g}, {hi:g}]")
        controller = ScheduledHinf(args.schedule)
    check_steps(args.dt, float(sc.duration))  # before the folder is made: a clean exit 2
    proj = write_mission_project(prepare_dir(args.out), sc, controller, dt=args.dt)
    if args.json:
        print_json({"out": str(proj.folder), "files": list(proj.files), "n_steps": proj.n_steps})
        return 0
    print(f"wrote {len(proj.files)} files to {proj.folder}: {', '.join(proj.files)}")
    print(f"build and run: make -C {proj.folder} && {proj.folder / 'mission'}")
    return 0


def _controller_only(args: argparse.Namespace) -> int:
    """``--controller-only``: the C99 controller library, Makefile and vectors.csv."""
    from auvcas.control.scheduled_hinf import ScheduledHinf
    from auvcas.design.schedule import verify_schedule
    from auvcas.export.embedded import vector_plan, write_controller_project
    from auvcas.sim.closed_loop import build_closed_loop, scenario_controller
    from auvcas.sim.sampled import reference_vectors
    from auvcas.sim.scenarios import scenario

    if not args.controller_only or args.rate is None:
        raise ValueError("--rate HZ and --controller-only go together")
    if args.speed_profile is not None or args.dt != DEFAULT_DT:
        raise ValueError("--speed-profile and --dt do not apply to --controller-only")
    vehicle = vehicle_from_args(args)
    overrides: dict = {"vehicle": vehicle, "surge": vehicle.nominal_speed}
    if args.gain is not None:
        overrides["gain"] = args.gain
    sc = scenario("nominal", **overrides)
    controller = None
    if args.schedule is not None:
        if args.gain is not None:
            raise ValueError("--gain and --schedule exclude each other")
        verify_schedule(args.schedule, vehicle)  # re-run the file's certificate on this vehicle
        controller = ScheduledHinf(args.schedule)
    speeds = None
    if controller is not None:  # the mission ramps over the schedule; nodes, ends, beyond
        sc, speeds = vector_plan(sc, controller)
    cl = build_closed_loop(sc, controller or scenario_controller(sc))
    vectors = reference_vectors(sc, cl.controller, args.rate, speeds=speeds)
    proj = write_controller_project(
        prepare_dir(args.out), cl.controller, cl.ctx, args.rate, vectors
    )
    if args.json:
        sched = None
        if controller is not None:
            sched = {"grid": controller.grid.tolist(), "K": controller.table.tolist()}
        print_json(
            {
                "out": str(proj.folder),
                "files": list(proj.files),
                "n_vectors": proj.n_vectors,
                "rate_hz": args.rate,
                "gain": None if controller is not None else cl.controller.K.tolist(),
                "schedule": sched,
                "vector_speeds": None if speeds is None else speeds.tolist(),
                "vehicle": vehicle.name,
            }
        )
        return 0
    print(f"wrote {len(proj.files)} files to {proj.folder}: {', '.join(proj.files)}")
    if controller is not None:
        lo, hi = controller.grid[0], controller.grid[-1]
        n = controller.grid.size
        print(f"gain table: {n} speeds in [{lo:g}, {hi:g}] m/s (K clamped outside)")
    print(
        f"self-check: make -C {proj.folder} test  ({proj.n_vectors} vectors, tolerance 1e-12 rad)"
    )
    return 0
