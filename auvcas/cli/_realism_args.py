"""Command-line options of the realism loop: control rate, servo, noise, faults."""

from __future__ import annotations

import argparse

from auvcas.cli._common import bounded, finite_pair_list, positive
from auvcas.core.names import CONTROL_RATE_RANGE_HZ, ESTIMATOR_NAMES, REALISM_PRESET_NAMES
from auvcas.estimation.sensors import DEFAULT_SENSORS, parse_sensors

#: Controller name of software-in-the-loop: the compiled C99 H-inf controller.
C_SIL = "c-sil"


def add_realism_arguments(p: argparse.ArgumentParser) -> None:
    """Add ``--realism --control-rate --actuator-tau --rate-limit --noise --seed --fault``."""
    g = p.add_argument_group("realism (default: the paper's ideal loop; docs/sensor-noise.md)")
    g.add_argument(
        "--realism", choices=REALISM_PRESET_NAMES, default=None,
        help="named variant: 10 Hz ZOH with the default servo (tau 0.1 s, 0.5 rad/s); noisy "
        "adds sensor noise; fault-* a fault at 210 s (loe keeps 50 %% lift, stuck, hard-over "
        "to +limit). The flags below override its parts",
    )  # fmt: skip
    g.add_argument(
        "--control-rate",
        type=bounded(*CONTROL_RATE_RANGE_HZ, "Hz"),
        default=None,
        metavar="HZ",
        help="sampled-data control at HZ with a zero-order hold (1/HZ a multiple of --dt); "
        "the plant between samples runs on --backend (c, rk4 or cvodes)",
    )
    g.add_argument(
        "--actuator-tau",
        type=positive,
        default=None,
        metavar="S",
        help="stern servo time constant [s] (adds the servo; default 0.1 s)",
    )
    g.add_argument(
        "--rate-limit",
        type=positive,
        default=None,
        metavar="RAD_S",
        help="stern servo rate limit [rad/s] (adds the servo; default 0.5 rad/s)",
    )
    g.add_argument(
        "--noise",
        action="store_true",
        help="sensor noise with the default sigmas (needs --control-rate)",
    )
    g.add_argument("--seed", type=int, default=None, metavar="N", help="noise seed (default 0)")
    g.add_argument("--fault", type=finite_pair_list("auvcas.model.actuator:parse_fault"),
                   default=None, metavar="KIND:T[:VALUE]",
                   help="stern fault: loe:T:KEPT_FRACTION, stuck:T, hardover:T[:+-1], bias:T:RAD "
                   "(adds the servo)")  # fmt: skip
    add_estimation_arguments(p)


def add_estimation_arguments(p: argparse.ArgumentParser) -> None:
    """Add ``--estimator none|kf|ekf`` and ``--sensors``."""
    g = p.add_argument_group("estimation (output feedback; needs --control-rate)")
    g.add_argument(
        "--estimator", choices=ESTIMATOR_NAMES, default="none",
        help="none: no estimator (the law reads the state, noisy with --noise); kf: "
        "Kalman filter designed at the design speed; ekf: extended KF on the nonlinear "
        "model at U(t). Both carry heave and pitch disturbance states that the H-inf law "
        "cancels (offset-free depth); the sensors are noisy at their sigmas (seed: "
        "simulate's --seed, a campaign's run seeds)",
    )  # fmt: skip
    g.add_argument(
        "--sensors", type=finite_pair_list(parse_sensors), default=None,
        metavar="NAME[=SIGMA][@HZ],...",
        help="measured channels of the estimator: depth [m], pitch [rad], pitch_rate "
        "[rad/s], heave [m/s] (DVL); default depth,pitch,pitch_rate at the cited sigmas "
        "(docs/sensor-noise.md); =SIGMA sets a noise sigma, @HZ a rate dividing the control rate",
    )  # fmt: skip


def estimation_from_args(args: argparse.Namespace, realism):
    """The :class:`~auvcas.sim.estimated.Estimation` the flags ask for, or None.

    Raises
    ------
    ValueError
        An estimator or sensors without a control rate; sensors without an estimator.
    """
    kind = getattr(args, "estimator", "none")
    sensors = getattr(args, "sensors", None)
    if kind == "none":
        if sensors is not None:
            raise ValueError("--sensors needs --estimator kf or ekf")
        return None
    if realism is None or realism.control_rate is None:
        raise ValueError(f"--estimator {kind} needs --control-rate (it runs at the control rate)")
    if getattr(args, "controller", None) == C_SIL:
        raise ValueError(f"--estimator {kind} runs in Python; --controller c-sil has none yet")
    sensors = DEFAULT_SENSORS if sensors is None else sensors
    sensors.every(realism.control_rate)
    from auvcas.sim.estimated import Estimation

    return Estimation(kind=kind, sensors=sensors)


def realism_from_args(args: argparse.Namespace):
    """The :class:`~auvcas.sim.sampled.Realism` the flags ask for, or None for the ideal loop.

    Precedence: the mission file's ``[realism]`` table, replaced by ``--realism NAME``,
    then each flag overrides its part.
    """
    from auvcas.sim.sampled import Realism, override_realism, realism_from_mapping, realism_preset

    mission = getattr(args, "mission", None)
    base = Realism()
    if mission is not None and mission.realism is not None:
        base = realism_from_mapping(mission.realism, filename="mission file")
    if args.realism:
        base = realism_preset(args.realism)
    real = override_realism(
        base, control_rate=args.control_rate, tau=args.actuator_tau,
        rate_limit=args.rate_limit, fault=args.fault, noise=args.noise, seed=args.seed,
    )  # fmt: skip
    if args.controller == C_SIL and real.control_rate is None:
        raise ValueError("--controller c-sil needs --control-rate")
    return None if real == Realism() else real


def run_realistic(sc, controller, realism, args: argparse.Namespace, dt: float, estimation=None):
    """Simulate with ``realism`` (the C controller for ``--controller c-sil``; the
    estimator of ``estimation`` between sensors and law)."""
    from auvcas.export.embedded import CController
    from auvcas.sim.closed_loop import build_closed_loop, scenario_controller
    from auvcas.sim.estimated import simulate_estimated
    from auvcas.sim.sampled import Realism, simulate_realistic

    realism = realism or Realism()
    if estimation is not None:
        return simulate_estimated(sc, controller, realism, estimation, backend=args.backend,
                                  dt=dt)  # fmt: skip
    sampler = None
    if args.controller == C_SIL:
        cl = build_closed_loop(sc, controller or scenario_controller(sc))
        sampler = CController(cl.controller, cl.ctx, realism.control_rate)
    return simulate_realistic(sc, controller, realism, backend=args.backend, dt=dt,
                              sampler=sampler)  # fmt: skip
