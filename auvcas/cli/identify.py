"""``auvcas identify``: fit coefficients to logs; write the vehicle file and its evidence."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from auvcas.cli._common import positive, print_json, whole_number
from auvcas.cli._vehicle_arg import add_vehicle_argument, vehicle_from_args

HELP = "identify hydrodynamic coefficients from logs (multiple shooting + IPOPT), with uncertainty"


def _segment(text: str) -> float | None:
    if text.strip().lower() == "none":
        return None
    return positive(text)


def _names(text: str) -> tuple[str, ...]:
    from auvcas.identify.parameters import parse_free

    try:
        return parse_free(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _bias_channels(text: str) -> tuple[str, ...]:
    names = tuple(c.strip() for c in text.split(",") if c.strip())
    bad = [c for c in names if c not in ("w", "q", "theta", "z")]
    if bad:
        raise argparse.ArgumentTypeError(f"unknown channel {bad[0]!r}; channels: w, q, theta, z")
    return names


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``identify`` sub-command to ``sub``."""
    p = sub.add_parser(
        "identify",
        help=HELP,
        description=(
            "Estimate the --free coefficients of the --vehicle (the start) from one or more "
            "logs (CSV: t and any of z, theta, q, w, delta, U; optional sidecar FILE.toml "
            "with units and sigma; see docs/identification.md). Multiple shooting on the "
            "CasADi model, solved by IPOPT with exact derivatives; weights are the inverse "
            "sensor variances. Writes the vehicle file --out (base = the start, the "
            "identified fields with their standard errors as comments) and "
            "identification.json beside it (estimates, covariance, correlation, singular "
            "values and unidentifiable directions, fit statistics, IPOPT status and "
            "iterations). A failed fit exits 1 with IPOPT's status and writes nothing."
        ),
        epilog="Rehearse on synthetic data: auvcas simulate --out DIR, then auvcas log.",
    )
    p.add_argument(
        "--log", type=Path, action="append", default=None, metavar="FILE.csv",
        help="a log to fit (repeat for several manoeuvres, fitted together)",
    )  # fmt: skip
    add_vehicle_argument(p, default="remus100")
    p.add_argument(
        "--free", type=_names, required=True, metavar="NAME,...",
        help="vehicle fields to estimate, e.g. Z_uw,M_uw,M_uq,M_uuds (SI, see 'auvcas "
        "vehicles --template' for units)",
    )  # fmt: skip
    p.add_argument(
        "--out", type=Path, default=None, metavar="FILE.toml",
        help="identified vehicle file to write (identification.json goes beside it)",
    )  # fmt: skip
    p.add_argument("--name", default=None, help="name of the identified vehicle")
    p.add_argument(
        "--biases", type=_bias_channels, default=(), metavar="CH,...",
        help="also estimate a constant sensor bias on these channels (w, q, theta, z)",
    )  # fmt: skip
    p.add_argument(
        "--segment", type=_segment, default=10.0, metavar="S|none",
        help="segment length [s]: each segment of a log has its own fitted initial state "
        "(default 10); 'none': one per log (plain output error)",
    )  # fmt: skip
    p.add_argument(
        "--substeps", type=whole_number(1), default=2,
        help="RK4 steps per log sample interval (default 2)",
    )  # fmt: skip
    p.add_argument(
        "--max-iter", type=whole_number(1), default=200, help="IPOPT iteration limit (200)"
    )
    p.add_argument(
        "--validate", type=Path, default=None, metavar="FILE.csv",
        help="held-out log: report the RMS prediction error per channel of the identified "
        "and the start vehicle and write validation.png beside --out",
    )  # fmt: skip
    p.add_argument("--json", action="store_true", help="print identification.json's content")
    p.add_argument(
        "--suggest-manoeuvre", action="store_true",
        help="instead of fitting: propose an open-loop stern profile (steps, doublets, "
        "3-2-1-1 within the stern limit, flown from the level trim) that best determines "
        "--free on the --vehicle, from the Fisher information (E-optimal); prints the "
        "--stern-profile and, with --out FILE.toml, writes a mission file to fly it with "
        "'auvcas simulate --controller open-loop --stern-profile ... --mission FILE.toml'",
    )  # fmt: skip
    p.add_argument(
        "--surge", type=positive, default=None, metavar="U",
        help="with --suggest-manoeuvre: surge speed [m/s] (default the vehicle's nominal)",
    )  # fmt: skip
    p.add_argument(
        "--duration", type=positive, default=10.0, metavar="S",
        help="with --suggest-manoeuvre: manoeuvre length [s] (default 10)",
    )  # fmt: skip
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``auvcas identify``."""
    from auvcas.identify import (
        FitOptions,
        identify,
        load_log,
        plot_validation,
        validate,
        write_identification,
    )

    if args.out is not None and args.out.suffix.lower() != ".toml":
        raise ValueError(f"--out must name a .toml file, got {str(args.out)!r}")
    base = vehicle_from_args(args)
    if args.suggest_manoeuvre:
        return _suggest(args, base)
    if not args.log:
        raise ValueError("give at least one --log FILE.csv (or --suggest-manoeuvre)")
    logs = [load_log(path) for path in args.log]
    held = load_log(args.validate) if args.validate is not None else None
    options = FitOptions(
        segment=args.segment,
        substeps=args.substeps,
        biases=args.biases,
        max_iter=args.max_iter,
    )
    fit = identify(logs, base, args.free, options)
    vehicle = fit.vehicle(args.name)
    extra = {}
    val = None
    if held is not None:
        val = validate(vehicle, base, held, options)
        extra["validation"] = val.to_dict()
    files = []
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        files = list(write_identification(fit, args.out, name=args.name, extra=extra))
        if val is not None:
            plot_validation(val, held, args.out.parent / "validation.png")
            files.append(args.out.parent / "validation.png")
    if args.json:
        info = fit.to_dict()
        info.update(extra, vehicle=vehicle.name)
        print_json(info)
        return 0
    speeds = [f"{log.U.min():g}-{log.U.max():g}" for log in logs]
    print(
        f"identified {len(fit.free)} coefficient(s) of {base.name} from {len(logs)} log(s) "
        f"({sum(log.n for log in logs)} samples, U {', '.join(speeds)} m/s): IPOPT "
        f"{fit.status} in {fit.iterations} iterations, {fit.solve_time:.2f} s"
    )
    print(f"{'field':<10}{'start':>12}{'estimate':>14}{'std err':>12}{'rel [%]':>9}  identifiable")
    for n in fit.free:
        est, se = fit.estimates[n], fit.standard_errors[n]
        rel = 100 * se / abs(est) if est else float("inf")
        ok = "yes" if fit.identifiable[n] else "NO"
        print(f"{n:<10}{fit.start[n]:>12.5g}{est:>14.6g}{se:>12.3g}{rel:>9.2g}  {ok}")
    for c, b in fit.biases.items():
        print(f"bias {c:<5}{'':>12}{b:>14.4g}{fit.bias_standard_errors[c]:>12.3g}")
    chans = ", ".join(
        f"{c} {fit.rms_residual[c]:.3g} (sigma {fit.sigma[c]:.3g})" for c in fit.rms_residual
    )
    print(f"fit: reduced chi^2 {fit.reduced_chi2:.3g}; RMS residual (SI) {chans}")
    for d in fit.unidentifiable:
        vec = ", ".join(f"{v:+.2f} {k}" for k, v in d.vector.items() if abs(v) >= 0.05)
        print(
            f"warning: unidentifiable direction (standard error {d.standard_error:.3g} in "
            f"units of the start values): {vec}",
            file=sys.stderr,
        )
    if val is not None:
        for c in val.identified.rms:
            print(
                f"validation {c}: RMS identified {val.identified.rms[c]:.3g}, base "
                f"{val.base.rms[c]:.3g}, sigma {val.sigma[c]:.3g}"
            )
    for f in files:
        print(f"wrote {f}")
    return 0


def _suggest(args: argparse.Namespace, base) -> int:
    """``--suggest-manoeuvre``: print (and write) the best candidate stern profile."""
    from auvcas.core._io import atomic_write_text
    from auvcas.identify.fit import FitOptions
    from auvcas.identify.manoeuvre import suggest_manoeuvre

    m = suggest_manoeuvre(
        base,
        args.free,
        surge=args.surge,
        duration=args.duration,
        options=FitOptions(segment=args.segment, substeps=args.substeps),
    )
    if args.json:
        print_json(
            {
                "vehicle": base.name,
                "surge": m.surge,
                "duration": m.duration,
                "kind": m.kind,
                "stern_profile": m.profile(),
                "x0": list(m.x0),
                "min_singular_value": m.min_singular_value,
                "relative_standard_errors": m.standard_errors,
                "max_pitch_deviation_rad": m.max_pitch,
                "candidates": m.candidates,
                "flyable": m.flyable,
            }
        )
    else:
        print(
            f"vehicle {base.name} at {m.surge:g} m/s, {m.duration:g} s from the level trim: "
            f"best of {m.candidates} candidates ({m.flyable} keep the pitch within 30 deg "
            f"of trim): {m.kind} (pitch within "
            f"{m.max_pitch:.3g} rad of trim)"
        )
        print(f"--stern-profile {m.profile()}")
        ses = ", ".join(f"{n} {100 * v:.2g} %" for n, v in m.standard_errors.items())
        print(f"predicted relative standard errors (one log, cited noise): {ses}")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(args.out, m.mission_toml())
        if not args.json:
            print(f"wrote {args.out}")
    return 0
