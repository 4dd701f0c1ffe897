"""``auvcas simulate``: run one mission's closed loop and print its tracking metrics."""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

from auvcas.cli._common import (
    add_scenario_argument,
    finite_pair_list,
    positive,
    print_json,
    speed,
    speed_profile,
    vector3,
)
from auvcas.cli._realism_args import (
    C_SIL,
    add_realism_arguments,
    estimation_from_args,
    realism_from_args,
    run_realistic,
)
from auvcas.cli._replay import run_replay
from auvcas.cli._vehicle_arg import (
    add_design_point_argument,
    add_vehicle_argument,
    check_speed_range,
    design_point_from_args,
    vehicle_from_args,
)
from auvcas.core._io import prepare_dir
from auvcas.core.names import (
    BACKEND_NAMES,
    DEFAULT_BACKEND,
    DEFAULT_DT,
    ControllerName,
    RunStatus,
    ScenarioName,
)

#: CLI name of the fault-tolerant controller (auvcas.faults.ftc; a sampler, not a law).
FTC = "hinf-ftc"

HELP = "simulate a mission's closed loop and print settling, overshoot and error per step"

#: Exit status of a run that finished but left the envelope (unbounded) or diverged; the
#: JSON (with ``--json``) is printed all the same.
EXIT_RUNAWAY = 3


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` sub-command to ``sub``."""
    p = sub.add_parser(
        "simulate",
        help=HELP,
        description=(
            "Simulate a depth mission (default: the paper's 2 m, 8 m, 6 m steps at 0, 200, "
            "400 s) with the backstepping guidance and a depth controller, and print the run "
            "status (settled / not settled / unbounded / diverged), per-step settling time "
            "(2 % band), overshoot and steady-state error (both in % of the step size), "
            "plus IAE, control energy and total variation of the stern angle. A run that is "
            f"unbounded or diverged prints a warning on stderr and exits {EXIT_RUNAWAY}."
        ),
        epilog=(
            "A gain whose first entry is negative must be written with '=', e.g. "
            "--gain=-3.04,23.5,15.3 (argparse reads a bare leading '-' as an option). "
            "How auvcas reads the paper: docs/paper-reading.md."
        ),
    )
    add_scenario_argument(p, default=str(ScenarioName.NOMINAL))
    p.add_argument(
        "--controller",
        choices=[*(str(n) for n in ControllerName), C_SIL, FTC],
        default=str(ControllerName.HINF),
        help="depth controller (default hinf); open-loop needs --stern-profile; c-sil: the "
        "compiled C99 H-inf controller in the loop (needs --control-rate); hinf-ftc: H-inf "
        "with fault detection, switch to the reliable gain on loss of effectiveness and "
        "emergency ascent on a stuck or hard-over fin (needs --ftc FILE from 'auvcas ftc'; "
        "10 Hz with the default servo unless --control-rate is given)",
    )
    p.add_argument(
        "--ftc",
        type=Path,
        default=None,
        metavar="FILE",
        help="FTC design of 'auvcas ftc' (gains and calibrated detector), for hinf-ftc",
    )
    p.add_argument(
        "--gain",
        type=vector3,
        default=None,
        metavar="k1,k2,k3",
        help="H-inf gain K (u = K e); default: from the LMI layer. Negative first entry: "
        "--gain=-3.04,23.5,15.3",
    )
    add_vehicle_argument(p)
    add_design_point_argument(p)
    p.add_argument(
        "--approach-angle",
        type=positive,
        default=None,
        metavar="RAD",
        help="maximum approach angle theta_I of the guidance [rad] (default 0.1)",
    )
    p.add_argument(
        "--surge",
        type=speed,
        default=None,
        metavar="U",
        help="design surge speed of the gain, and the run's constant speed unless "
        "--speed-profile is given [m/s] (default: the vehicle's nominal speed, 2 for paper)",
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
        "--schedule",
        type=finite_pair_list("auvcas.design.schedule:load_schedule"),
        default=None,
        metavar="FILE",
        help="gain schedule (schedule.json of 'auvcas schedule'): the controller evaluates "
        "K(U(t)) from it (controller hinf-scheduled); the speed must stay in its range",
    )
    p.add_argument(
        "--allow-extrapolation",
        action="store_true",
        help="accept surge speeds outside the vehicle's speed_range, and with --schedule let "
        "the speed leave the schedule's range (K is clamped; warns)",
    )
    p.add_argument(
        "--stern-profile",
        type=finite_pair_list("auvcas.control.open_loop:parse_stern_profile"),
        default=None,
        metavar="t:delta,...",
        help="open-loop stern angle: knots t [s]:delta [rad], held from each knot; units "
        "allowed, e.g. 0:5deg,100:-5deg "
        "(with --controller open-loop).  An open-loop run starts from rest, "
        "x0 = (0, 0, 0, z0) at the mission's initial depth, not from the closed-loop "
        "scenarios' perturbed (0.1, 0.1, 0.1, 0); a --mission file's x0 is kept",
    )
    p.add_argument(
        "--mission",
        type=finite_pair_list("auvcas.sim.mission_file:load_mission"),
        default=None,
        metavar="FILE.toml",
        help="mission file: depth steps, speed profile, duration, dt, initial state (see "
        "auvcas.sim.mission_file); flags given here override it",
    )
    p.add_argument(
        "--backend",
        choices=BACKEND_NAMES,
        default=str(DEFAULT_BACKEND),
        help="c (generated C, default; rk4 when no C compiler), rk4 (CasADi) or cvodes "
        "(reference); with --control-rate the plant between samples runs on it too",
    )
    p.add_argument(
        "--dt",
        type=positive,
        default=None,
        metavar="S",
        help=f"time step [s] (default {DEFAULT_DT:g}, or the mission file's)",
    )
    p.add_argument(
        "--duration",
        type=positive,
        default=None,
        metavar="S",
        help="mission length [s] (default 600, or the mission file's)",
    )
    p.add_argument("--out", type=Path, default=None, metavar="DIR", help="write DIR/trajectory.csv")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    add_realism_arguments(p)
    p.add_argument(
        "--replay",
        type=Path,
        default=None,
        metavar="FILE.json",
        help="re-run one Monte Carlo case (DIR/worst/<case>.json of auvcas montecarlo) with "
        "full trajectories, its figure (next to FILE, or in --out) and its metrics beside "
        "the campaign's; the other options are ignored",
    )
    p.set_defaults(func=run)


def _warn_stern_profile(knots, vehicle) -> None:
    """One warning line for the first knot of an open-loop stern profile beyond the limit."""
    limit = vehicle.stern_limit
    for i, (t, delta) in enumerate(knots):
        if abs(delta) > limit:
            print(
                f"warning: --stern-profile knot {i} (t = {t:g} s, delta = {delta:.4g} rad = "
                f"{math.degrees(delta):.3g} deg) is beyond the stern limit "
                f"{math.degrees(limit):.3g} deg of {vehicle.name}: the stern plane saturates",
                file=sys.stderr,
            )
            return


def run(args: argparse.Namespace) -> int:
    """Run ``auvcas simulate``."""
    from auvcas.sim.closed_loop import DivergenceError
    from auvcas.sim.controllers import make_controller
    from auvcas.sim.metrics import run_status
    from auvcas.sim.mission_file import apply_mission
    from auvcas.sim.scenarios import scenario
    from auvcas.sim.simulation import simulate

    if args.replay is not None:
        return run_replay(args)
    if (args.controller == FTC) != (args.ftc is not None):
        raise ValueError("--ftc FILE goes with --controller hinf-ftc, and it needs one")
    if args.gain is not None and args.controller not in (ControllerName.HINF, C_SIL):
        raise ValueError(f"--gain applies to --controller hinf only, not {args.controller!r}")
    if (args.controller == ControllerName.OPEN_LOOP) != (args.stern_profile is not None):
        raise ValueError("--stern-profile goes with --controller open-loop, and it needs one")
    if args.out is not None and args.out.exists() and not args.out.is_dir():
        raise ValueError(f"--out {str(args.out)!r} is an existing file, not a folder")
    vehicle = vehicle_from_args(args)
    check_speed_range(args, vehicle, [args.surge or vehicle.nominal_speed])
    if args.speed_profile is not None:
        check_speed_range(args, vehicle, args.speed_profile.speeds, "--speed-profile")
    if args.stern_profile is not None:
        _warn_stern_profile(args.stern_profile, vehicle)
    sc = scenario(args.scenario, vehicle=vehicle, surge=args.surge or vehicle.nominal_speed)
    dt = DEFAULT_DT
    if args.mission is not None:
        sc = apply_mission(sc, args.mission)
        dt = args.mission.dt
    overrides: dict = {}
    if args.duration is not None:
        overrides["duration"] = args.duration
    if args.speed_profile is not None:
        overrides["speed"] = args.speed_profile
    if args.approach_angle is not None:
        overrides["guidance"] = dataclasses.replace(sc.guidance, theta_I=args.approach_angle)
    if args.gain is not None:
        overrides["gain"] = args.gain
    overrides["design_point"] = design_point_from_args(args, sc.vehicle)
    if args.controller == ControllerName.OPEN_LOOP and args.mission is None:
        overrides["x0"] = (0.0, 0.0, 0.0, float(sc.depth_steps.z0))  # rest (help text)
    sc = dataclasses.replace(sc, **overrides)
    dt = args.dt if args.dt is not None else dt
    if dt > sc.duration:
        raise ValueError(f"--dt ({dt:g} s) must not exceed --duration ({sc.duration:g} s)")
    if args.controller == FTC:
        return _run_ftc(args, sc)
    options = {"knots": args.stern_profile} if args.stern_profile is not None else {}
    name = ControllerName.HINF if args.controller == C_SIL else args.controller
    if args.schedule is not None or name == ControllerName.HINF_SCHEDULED:
        name, options = ControllerName.HINF_SCHEDULED, _schedule_options(args, sc)
    controller = make_controller(name, sc, gain=args.gain, **options)
    realism = realism_from_args(args)
    if realism is not None and realism.control_rate is not None and name == ControllerName.HINF:
        _warn_sampling_margin(sc, controller.K, realism)
    estimation = estimation_from_args(args, realism)
    try:
        if realism is None:
            res = simulate(sc, controller, backend=args.backend, dt=dt)
        else:
            res = run_realistic(sc, controller, realism, args, dt, estimation)
    except DivergenceError as exc:
        return _diverged(args, sc, exc)
    status, why, metrics = run_status(res)
    cert = None
    if estimation is not None and res.controller in ("hinf",) and args.gain is None:
        from auvcas.sim.estimated import certify_estimated

        cert = certify_estimated(sc, estimation, realism.control_rate)
    if args.out is not None:
        prepare_dir(args.out)
        res.to_csv(args.out / "trajectory.csv")
    runaway = status == RunStatus.UNBOUNDED
    if runaway:
        print(f"warning: run {status}: {why}", file=sys.stderr)
    if args.json:
        out = metrics.to_dict() if metrics is not None else {"backend": res.backend}
        out.update(
            {
                "status": str(status),
                "status_reason": why or None,
                "scenario": sc.name,
                "controller": res.controller,
                "vehicle": sc.vehicle.name,
                "gain": None if res.gain is None else res.gain.tolist(),
                "dt": res.dt,
                "duration": float(res.t[-1]),
                "speed_profile": sc.profile.to_dict(),
                "final_state": res.x[-1].tolist(),
            }
        )
        if realism is not None:
            out["realism"] = realism.describe()
            out["controller"] = args.controller
        lqr = _lqr_evidence(controller)
        if lqr is not None:
            out["lqr"] = lqr
        if args.controller == ControllerName.OPEN_LOOP:
            out["open_loop_extremes"] = open_loop_extremes(res)
        if estimation is not None:
            out["estimation"] = estimation.describe()
            out["estimation_rms"] = res.estimation_rms()
            if cert is not None:
                out["output_feedback_certificate"] = cert.to_dict()
        print_json(out)
        return EXIT_RUNAWAY if runaway else 0
    gain = "" if res.gain is None else f", K = {_fmt_list(res.gain)}"
    shown = res.controller
    if args.controller == C_SIL:
        shown = f"c-sil (the compiled C99 {res.controller} controller)"
    print(
        f"scenario {sc.name}, vehicle {sc.vehicle.name}, controller {shown}{gain}, "
        f"backend {res.backend}"
    )
    lqr = _lqr_evidence(controller)
    if lqr is not None:
        eig = ", ".join(f"{re:.4g}{im:+.4g}j" for re, im in lqr["closed_loop_eigenvalues"])
        print(
            f"LQI design at U = {lqr['surge']:g} m/s about the trim (delta0 = "
            f"{lqr['delta0']:.4g} rad): running loop A_a - B_a K "
            f"{'Hurwitz' if lqr['stable'] else 'NOT Hurwitz'}, eigenvalues {eig}"
        )
        print(lqr["margins_summary"])
    print(f"status: {status}" + (f" ({why})" if why else ""))
    open_loop = args.controller == ControllerName.OPEN_LOOP
    if open_loop:  # no law tracks the steps: report the excursions, not step metrics
        ex = open_loop_extremes(res)
        print(
            f"open loop: depth {ex['depth_min_m']:.4g} to {ex['depth_max_m']:.4g} m, pitch "
            f"{ex['pitch_min_deg']:.3g} to {ex['pitch_max_deg']:.3g} deg, pitch rate "
            f"{ex['pitch_rate_min_deg_s']:.3g} to {ex['pitch_rate_max_deg_s']:.3g} deg/s, "
            f"heave {ex['heave_min_m_s']:.3g} to {ex['heave_max_m_s']:.3g} m/s"
        )
    if metrics is not None and not open_loop:
        print(f"{'step':<14}{'settling [s]':>14}{'overshoot [%]':>15}{'SSE [%]':>10}")
        for s in metrics.steps:
            st = "not settled" if s.settling_time_s is None else f"{s.settling_time_s:.2f}"
            label = f"{s.from_depth:g}->{s.to_depth:g} m"
            print(f"{label:<14}{st:>14}{s.overshoot_pct:>15.3f}{s.sse_pct:>10.3f}")
        print(
            f"IAE = {metrics.iae:.4g} m s, energy = {metrics.energy:.4g} rad^2 s, "
            f"total variation = {metrics.total_variation:.4g} rad"
        )
    if estimation is not None:
        rms = ", ".join(f"{k} {v:.3g}" for k, v in res.estimation_rms().items())
        print(f"{estimation.describe()}; estimation RMS (SI units): {rms}")
        if cert is not None:
            print(
                f"output-feedback certificate at U = {sc.surge:g} m/s, {cert.control_rate:g} Hz: "
                f"{'Schur-stable' if cert.schur else 'NOT Schur-stable'} (spectral radius "
                f"{cert.spectral_radius:.6f}); discrete H-inf norm disturbance -> certified "
                f"output {cert.hinf_output_feedback:.4g} with the estimator, "
                f"{cert.hinf_state_feedback:.4g} with the true state; state-feedback alpha "
                f"{cert.alpha:.4g}"
            )
    if args.out is not None:
        print(f"wrote {args.out / 'trajectory.csv'}")
    return EXIT_RUNAWAY if runaway else 0


def open_loop_extremes(res) -> dict[str, float]:
    """Depth [m], pitch [deg], pitch-rate [deg/s] and heave [m/s] extremes of a run."""
    import numpy as np

    x = np.asarray(res.x, dtype=float)
    pairs = {
        "depth": (x[:, 3], 1.0, "m"),
        "pitch": (x[:, 2], 180 / np.pi, "deg"),
        "pitch_rate": (x[:, 1], 180 / np.pi, "deg_s"),
        "heave": (x[:, 0], 1.0, "m_s"),
    }
    out: dict[str, float] = {}
    for name, (v, scale, unit) in pairs.items():
        out[f"{name}_min_{unit}"] = float(v.min() * scale)
        out[f"{name}_max_{unit}"] = float(v.max() * scale)
    return out


def _lqr_evidence(controller) -> dict | None:
    """The LQI design's own checks (running loop eigenvalues, margins), or None."""
    design = getattr(controller, "design", None)
    if getattr(controller, "name", None) != "lqr" or design is None:
        return None
    from auvcas.design.margins import lqi_margins

    m = lqi_margins(design.A_a, design.B_a, design.K)
    return {
        "K": design.K.ravel().tolist(),
        "surge": design.surge,
        "point": list(design.point),
        "delta0": design.delta0,
        "stable": design.stable,
        "closed_loop_eigenvalues": [[float(e.real), float(e.imag)] for e in design.closed_loop],
        "margins": m.to_dict(),
        "margins_summary": m.summary(),
    }


def _run_ftc(args: argparse.Namespace, sc) -> int:
    """``--controller hinf-ftc``: the run, its detection and its outcome."""
    import json

    from auvcas.faults.ftc import FTCDesign, simulate_ftc
    from auvcas.model.actuator import Actuator
    from auvcas.sim.metrics import run_status
    from auvcas.sim.sampled import PRESET_RATE, Realism

    try:
        design = FTCDesign.from_dict(json.loads(args.ftc.read_text()))
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"--ftc {args.ftc}: cannot read it ({exc})") from None
    except ValueError as exc:
        raise ValueError(f"--ftc {args.ftc}: {exc}") from None
    if design.vehicle != sc.vehicle.name or design.surge != sc.surge:
        raise ValueError(
            f"--ftc {args.ftc} was designed for vehicle {design.vehicle} at {design.surge:g} m/s, "
            f"not {sc.vehicle.name} at {sc.surge:g} m/s"
        )
    if args.control_rate is None and args.realism is None:
        args.control_rate = PRESET_RATE
    realism = realism_from_args(args) or Realism()
    if realism.actuator is None:
        realism = dataclasses.replace(realism, actuator=Actuator())
    sc = dataclasses.replace(sc, gain=design.nominal_gain)
    out = simulate_ftc(sc, realism, design.detector, design.reliable_gain, backend=args.backend)
    res = out.result
    status, why, metrics = run_status(res)
    det = out.detection
    summary = {
        "controller": FTC,
        "scenario": sc.name,
        "vehicle": sc.vehicle.name,
        "surge": sc.surge,
        "realism": realism.describe(),
        "outcome": out.outcome,
        "alarm_s": None if det is None else det.t_alarm,
        "isolated": None if det is None else det.kind,
        "estimate": None if det is None else det.value,
        "t_switch": out.t_switch,
        "t_abort": out.t_abort,
        "t_surfaced": out.t_surfaced,
        "status": str(status) if out.t_abort is None else "aborted (ascent)",
        "max_depth_error_after_switch": None,
    }
    if out.t_switch is not None:
        after = res.t >= out.t_switch
        summary["max_depth_error_after_switch"] = float(
            abs(res.x[after, 3] - res.z_ref[after]).max()
        )
    if args.json:
        if metrics is not None and out.t_abort is None:
            summary["metrics"] = metrics.to_dict()
        print_json(summary)
        return 0
    print(
        f"scenario {sc.name}, vehicle {sc.vehicle.name} at {sc.surge:g} m/s, controller "
        f"{FTC} ({realism.describe()})"
    )
    if det is None:
        print("detector: no alarm")
    else:
        est = "" if det.value is None else f" ({det.value:.3g})"
        print(
            f"detector: alarm at {det.t_alarm:g} s, isolated {det.kind}{est} at {det.t_isolated} s"
        )
    print(f"outcome: {out.outcome}")
    if summary["max_depth_error_after_switch"] is not None:
        print(
            f"max |depth error| after the switch: {summary['max_depth_error_after_switch']:.3f} m"
        )
    return 0


def _diverged(args: argparse.Namespace, sc, exc: Exception) -> int:
    status = getattr(exc, "status", str(RunStatus.DIVERGED))
    print(f"warning: run {status}: {exc}", file=sys.stderr)
    if args.json:
        print_json(
            {
                "status": status,
                "status_reason": str(exc),
                "diverged_at_s": exc.time,
                "scenario": sc.name,
                "controller": args.controller,
                "vehicle": sc.vehicle.name,
                "steps": None,
            }
        )
    else:
        print(f"status: {status} at t = {exc.time:.6g} s")
    return EXIT_RUNAWAY


#: Warn when the control rate is less than this factor above the slowest stable rate.
SAMPLING_WARN_FACTOR = 1.25


def _warn_sampling_margin(sc, K, realism) -> None:
    """Warn on stderr when ``--control-rate`` is within 25 % of the slowest stable rate.

    The rate is that of :func:`auvcas.design.running_loop.max_stable_period` on the design
    plant, with the servo's time constant when a servo is in the loop.
    """
    from auvcas.design.running_loop import max_stable_period

    tau = None if realism.actuator is None else realism.actuator.tau
    T = max_stable_period(sc.plant, K, sc.guidance, servo_tau=tau)
    if T <= 0:
        return
    slowest = 1.0 / T
    if realism.control_rate < SAMPLING_WARN_FACTOR * slowest:
        servo = "" if tau is None else f" with the servo (tau {tau:g} s)"
        print(
            f"warning: control rate {realism.control_rate:g} Hz is within "
            f"{100 * (SAMPLING_WARN_FACTOR - 1):.0f} % of the slowest rate at which the "
            f"linearised sampled loop{servo} is stable, {slowest:.3g} Hz",
            file=sys.stderr,
        )


def _schedule_options(args: argparse.Namespace, sc) -> dict:
    """``schedule=`` of controller hinf-scheduled; the run's speeds must lie in its range."""
    from auvcas.design.schedule import verify_schedule

    if args.schedule is None:
        raise ValueError("--controller hinf-scheduled needs --schedule FILE")
    if args.gain is not None:
        raise ValueError("--gain and --schedule exclude each other")
    verify_schedule(args.schedule, sc.vehicle)  # the file's certificate, re-run on this vehicle
    lo, hi = args.schedule.range
    ulo, uhi = sc.profile.range
    if ulo < lo or uhi > hi:
        msg = f"speed profile [{ulo:g}, {uhi:g}] m/s leaves the schedule's range "
        msg += f"[{lo:g}, {hi:g}] m/s"
        if not args.allow_extrapolation:
            raise ValueError(msg + " (--allow-extrapolation clamps K at the ends)")
        print(f"warning: {msg}; K(U) is clamped at the ends", file=sys.stderr)
    return {"schedule": args.schedule}


def _fmt_list(values) -> str:
    """``[a, b, c]`` with 4 significant digits."""
    return "[" + ", ".join(f"{float(v):.4g}" for v in values) + "]"
