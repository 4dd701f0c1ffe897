"""``auvcas simulate``: run one scenario's closed loop and print its tracking metrics."""

from __future__ import annotations

import argparse
from pathlib import Path

from auvcas.cli._common import positive, print_json, speed_profile, vector3
from auvcas.names import BackendName, ControllerName, ScenarioName

HELP = "simulate a scenario's closed loop and print settling, overshoot and error per step"


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` sub-command to ``sub``."""
    p = sub.add_parser(
        "simulate",
        help=HELP,
        description=(
            "Simulate the depth mission of a scenario (2 m, 8 m, 6 m steps at 0, 200, 400 s) "
            "with the backstepping guidance and a depth controller, and print per-step "
            "settling time (2 % band), overshoot and steady-state error, plus IAE, control "
            "energy and total variation of the stern angle."
        ),
        epilog=(
            "A gain whose first entry is negative must be written with '=', e.g. "
            "--gain=-3.04,23.5,15.3 (argparse reads a bare leading '-' as an option)."
        ),
    )
    p.add_argument(
        "--scenario",
        choices=[str(n) for n in ScenarioName],
        required=True,
        help="paper case: nominal, perturbed (D_i omega(t)) or uncertain (+ M Delta(t) N x)",
    )
    p.add_argument(
        "--controller",
        choices=[str(n) for n in ControllerName],
        default="hinf",
        help="depth controller (default hinf)",
    )
    p.add_argument(
        "--gain",
        type=vector3,
        default=None,
        metavar="k1,k2,k3",
        help="H-inf gain K (u = K e); default: from the LMI layer. Negative first entry: "
        "--gain=-3.04,23.5,15.3",
    )
    p.add_argument(
        "--approach-angle",
        type=positive,
        default=None,
        metavar="RAD",
        help="maximum approach angle theta_I of the guidance [rad] (default 0.1)",
    )
    p.add_argument(
        "--surge",
        type=positive,
        default=2.0,
        metavar="U",
        help="design surge speed of the gain, and the run's constant speed unless "
        "--speed-profile is given [m/s] (default 2)",
    )
    p.add_argument(
        "--speed-profile",
        type=speed_profile,
        default=None,
        metavar="t:U,...",
        help="surge speed U(t) of the run as knots t [s]:U [m/s], piecewise-linear between "
        "them and constant outside, e.g. 0:1.5,300:2.5 (the gain stays the one designed at "
        "--surge)",
    )
    p.add_argument(
        "--backend",
        choices=[str(n) for n in BackendName],
        default="c",
        help="c (generated C, default), rk4 (CasADi) or cvodes (reference)",
    )
    p.add_argument(
        "--dt", type=positive, default=0.01, metavar="S", help="time step [s] (default 0.01)"
    )
    p.add_argument(
        "--duration",
        type=positive,
        default=600.0,
        metavar="S",
        help="mission length [s] (default 600)",
    )
    p.add_argument("--out", type=Path, default=None, metavar="DIR", help="write DIR/trajectory.csv")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``auvcas simulate``."""
    import dataclasses

    from auvcas.controllers import make_controller
    from auvcas.guidance import Guidance
    from auvcas.metrics import mission_metrics
    from auvcas.scenarios import scenario
    from auvcas.simulate import simulate

    if args.gain is not None and args.controller != "hinf":
        raise ValueError(f"--gain applies to --controller hinf only, not {args.controller!r}")
    if args.dt > args.duration:
        raise ValueError(f"--dt ({args.dt:g} s) must not exceed --duration ({args.duration:g} s)")
    overrides: dict = {"surge": args.surge, "duration": args.duration}
    if args.speed_profile is not None:
        overrides["speed"] = args.speed_profile
    if args.approach_angle is not None:
        overrides["guidance"] = dataclasses.replace(Guidance(), theta_I=args.approach_angle)
    if args.gain is not None:
        overrides["gain"] = args.gain
    sc = scenario(args.scenario, **overrides)
    controller = make_controller(args.controller, sc, gain=args.gain)
    res = simulate(sc, controller, backend=args.backend, dt=args.dt, duration=args.duration)
    metrics = mission_metrics(res)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        res.to_csv(args.out / "trajectory.csv")
    if args.json:
        out = metrics.to_dict()
        out.update(
            {
                "scenario": sc.name,
                "controller": res.controller,
                "gain": None if res.gain is None else res.gain.tolist(),
                "dt": res.dt,
                "speed_profile": sc.profile.to_dict(),
                "duration": float(res.t[-1]),
                "final_state": res.x[-1].tolist(),
            }
        )
        print_json(out)
        return 0
    gain = "" if res.gain is None else f", K = {_fmt_list(res.gain)}"
    print(f"scenario {sc.name}, controller {res.controller}{gain}, backend {res.backend}")
    print(f"{'step':<14}{'settling [s]':>14}{'overshoot [%]':>15}{'SSE [%]':>10}")
    for s in metrics.steps:
        st = "not settled" if s.settling_time_s is None else f"{s.settling_time_s:.2f}"
        label = f"{s.from_depth:g}->{s.to_depth:g} m"
        print(f"{label:<14}{st:>14}{s.overshoot_pct:>15.3f}{s.sse_pct:>10.3f}")
    print(
        f"IAE = {metrics.iae:.4g} m s, energy = {metrics.energy:.4g} rad^2 s, "
        f"total variation = {metrics.total_variation:.4g} rad"
    )
    if args.out is not None:
        print(f"wrote {args.out / 'trajectory.csv'}")
    return 0


def _fmt_list(values) -> str:
    """``[a, b, c]`` with 4 significant digits."""
    return "[" + ", ".join(f"{float(v):.4g}" for v in values) + "]"
