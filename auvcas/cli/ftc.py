"""``auvcas ftc``: the fault-tolerant design: reliable gain plus a calibrated detector."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from auvcas.cli._common import add_scenario_argument, positive, print_json
from auvcas.cli._vehicle_arg import (
    add_design_point_argument,
    add_vehicle_argument,
    design_point_from_args,
    vehicle_from_args,
)

HELP = "design hinf-ftc: reliable H-inf gain and a fault detector calibrated by Monte Carlo"

DESCRIPTION = """\
Design what the fault-tolerant controller hinf-ftc needs and write it to one JSON file:

  - the scenario's nominal H-inf gain and its reliable gain (one Lyapunov matrix for every
    stern-plane effectiveness lambda in [--effectiveness-min, 1], as design --reliable);
  - the fault detector: a parity residual (the fin angle the measured motion shows minus
    the servo model's), its windowed mean square J, and the alarm threshold on J set from
    --false-alarm-rate (alarms per hour of mission) as a quantile of the per-mission maxima
    of J over --runs fault-free missions with sensor noise, the draws' coefficient
    spread (--spread) and one noise seed per run.

--evaluate N flies N more seeded missions (half fault-free, half with one random fault:
kind uniform over loe / stuck / hardover, time U[50, 550] s, lambda U[0.3, 1]) and prints
the detection delay (p50, p95), false alarms per hour, missed detections and isolation
accuracy. Each mission takes a few seconds (10 Hz sampled loop, C plant).

Use the file with: auvcas simulate --controller hinf-ftc --ftc FILE --fault KIND:T[:VALUE].
"""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``ftc`` sub-command to ``sub``."""
    p = sub.add_parser(
        "ftc", help=HELP, description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )  # fmt: skip
    add_scenario_argument(p, default="nominal")
    add_vehicle_argument(p)
    add_design_point_argument(p)
    p.add_argument("--surge", type=positive, default=None, metavar="U",
                   help="design speed U [m/s] (default: the vehicle's nominal speed)")  # fmt: skip
    p.add_argument("--effectiveness-min", type=positive, default=0.3, metavar="L",
                   help="lambda_min of the reliable gain, in (0, 1] (default 0.3)")  # fmt: skip
    p.add_argument("--runs", type=int, default=24, metavar="N",
                   help="fault-free calibration missions (default 24)")  # fmt: skip
    p.add_argument("--seed", type=int, default=0, metavar="S", help="campaign seed (default 0)")
    p.add_argument("--false-alarm-rate", type=positive, default=0.5, metavar="R",
                   help="false alarms per hour the threshold is for (default 0.5)")  # fmt: skip
    p.add_argument("--spread", type=positive, default=0.2, metavar="S",
                   help="coefficient spread of the drawn vehicles (default 0.2)")  # fmt: skip
    p.add_argument("--duration", type=positive, default=None, metavar="T",
                   help="mission length [s] (default 600)")  # fmt: skip
    p.add_argument("--evaluate", type=int, default=0, metavar="N",
                   help="also evaluate the detector on N new missions")  # fmt: skip
    p.add_argument("--out", type=Path, required=True, metavar="FILE", help="FTC design JSON")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``auvcas ftc``."""
    import dataclasses

    from auvcas.campaign.fault_detection import calibrate, evaluate
    from auvcas.core._io import write_json
    from auvcas.design.reliable import design_reliable
    from auvcas.faults.ftc import FTCDesign
    from auvcas.sim.scenarios import resolve_gain, scenario

    if args.runs < 2:
        raise ValueError(f"--runs must be >= 2, got {args.runs}")
    if args.evaluate < 0:
        raise ValueError(f"--evaluate must be >= 0, got {args.evaluate}")
    if args.effectiveness_min > 1:
        raise ValueError(f"--effectiveness-min must be in (0, 1], got {args.effectiveness_min:g}")
    vehicle = vehicle_from_args(args)
    sc = scenario(
        args.scenario, vehicle=vehicle, surge=args.surge or vehicle.nominal_speed,
        design_point=design_point_from_args(args, vehicle),
    )  # fmt: skip
    if args.duration is not None:
        sc = dataclasses.replace(sc, duration=args.duration)
    rel = design_reliable(sc.name, sc.plant, effectiveness_min=args.effectiveness_min)
    det = calibrate(sc, runs=args.runs, seed=args.seed, false_alarm_rate=args.false_alarm_rate,
                    spread=args.spread)  # fmt: skip
    design = FTCDesign(
        vehicle=vehicle.name, surge=sc.surge, case=sc.name, nominal_gain=resolve_gain(sc),
        reliable_gain=rel.K.reshape(3), lambda_min=rel.lambda_min, reliable_alpha=rel.alpha,
        detector=det,
    )  # fmt: skip
    write_json(args.out, design.to_dict())
    out = design.to_dict()
    if args.evaluate:
        out["evaluation"] = evaluate(sc, det, runs=args.evaluate, seed=args.seed + 1,
                                     spread=args.spread).to_dict()  # fmt: skip
    if args.json:
        print_json(out)
        return 0
    print(f"vehicle {vehicle.name}, scenario {sc.name}, surge U = {sc.surge:g} m/s")
    print(f"reliable gain K = {rel.K.ravel().round(4).tolist()} for lambda in "
          f"[{rel.lambda_min:g}, 1], alpha = {rel.alpha:.6g}")  # fmt: skip
    print(f"detector: sigma0 = {det.sigma0:.4g} rad, threshold J > {det.threshold:.4g} "
          f"(window {det.window} samples), set for {det.false_alarm_rate:g} false alarms per "
          f"hour from {args.runs} fault-free missions")  # fmt: skip
    if args.evaluate:
        e = out["evaluation"]
        print(json.dumps({k: v for k, v in e.items() if k != "records"}, indent=1))
    print(f"wrote {args.out}")
    return 0
