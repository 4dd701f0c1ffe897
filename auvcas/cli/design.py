"""``auvcas design``: a certified H-infinity state-feedback gain for one paper scenario."""

from __future__ import annotations

import argparse

from auvcas.cli._common import (
    add_scenario_argument,
    format_matrix,
    lmi_options,
    number,
    positive,
    print_json,
    speed,
)
from auvcas.cli._vehicle_arg import (
    add_extrapolation_argument,
    add_vehicle_argument,
    check_speed_range,
    vehicle_from_args,
)
from auvcas.core._io import prepare_dir
from auvcas.design.options import OPTION_RANGES, LMIOptions  # light: no solver

HELP = "synthesise a certified H-infinity gain K (LMI of Theorem 3 or 4) for a scenario"

DESCRIPTION = """\
Solve the scenario's LMI (cvxpy + Clarabel) at surge speed U and print the gain K of
u = K e, alpha (and its split into the dynamic part and the feedthrough floor), beta, the
system the certificate is about (A_cl, B_w, C_z, D_zw) and the certificate recomputed in
numpy (LMI margins, eigenvalues of both loops A + B K and A + B K T, ||K||_2, closed-loop
H-infinity norm by an independent Hamiltonian method, and for 'uncertain' the norm on
sampled Delta), and the classical loop margins with the loop broken at the plant input
(the stern-plane angle delta): gain and phase margins (python-control
stability_margins), the balanced disk margin alpha = 1/||S - 1/2||_inf (Seiler, Packard
and Gahinet 2020) and the peaks of |S| and |T|, S = 1/(1 + L), L = -K T (sI - A)^-1 B.

  nominal    Theorem-3 LMI (Eq. 21) with D_i = B, D_o = 0
  perturbed  Theorem 3, Eq. 21, with our D_i, D_o (g1 = g2 = 0.01, eps = 0.001, W_u = 0.01)
  uncertain  Theorem 4, Eq. 24 (last block -beta I), M = I and N as printed

Defaults (auvcas.design.policy.SCENARIO_DEFAULTS): --max-gain 20 (an LMI constraint guaranteeing
||K||_2 <= 20; the paper's gains have ||K||_2 of about 17 to 28), decay rate 0.1 1/s
(closed-loop poles left of -0.1), performance output z = [C x; rho u] with --effort-weight
1 (from the trade-off study, see --sweep; 0 gives the paper's z = C x), alpha taken 5 %
above its minimum and the gain from a central feasible point there (the minimiser itself
rides the gain bound), and the design is made in the guidance-error coordinates
e = (w, q, theta - w/U), because theta_D contains atan(w/U), so that the certificate is
about the loop the controller closes (A + B K T); every certificate also checks the loop
that runs, (w, q, theta, z) with the guidance's depth term closed. On (A, B) alone it is
the minimiser at the gain bound that fails in that loop (it chatters and does not settle);
a feasibility solve of the printed Theorem 3 (--feasibility-alpha 1.7463) and the paper's
own case-2 and case-3 gains are stable in A + B K T and in the running loop, and settle;
the printed Theorem 4 at alpha = 167.8 is refused (its running loop is unstable).

Paper mode: --feasibility-alpha A solves the LMI at the given alpha with no objective, as
the paper did with YALMIP, in the paper's form (the LMI on (A, B) in x-coordinates, z = C x,
no gain bound, no decay rate, unless given).  (A, B) is the Jacobian at the origin, like
every design here, not the paper's printed A (which is not that Jacobian,
docs/paper-reading.md section 2).  A + B K T and the running loop (w, q, theta, z) with the
guidance closed must still be Hurwitz: otherwise the gain is refused with status
unstable-running-loop (exit 1).

--sweep effort-weight=LO:HI:N runs the trade-off study over N effort weights from LO to HI
for all three scenarios (add --simulate for the mission columns: peak stern angle,
settling time, time at the stern limit; ~0.5 s per run) and prints a table; with --out DIR
it writes DIR/tradeoff.json and DIR/tradeoff.png.

Reliable design: --reliable solves the scenario's LMI at both vertices of a stern-plane
loss of effectiveness, B -> lambda B with lambda in [--effectiveness-min, 1] (default 0.3),
with one Lyapunov matrix, so the bound alpha holds for every lambda in the interval. It is
re-checked in numpy at the vertices and on a dense lambda grid (eigenvalues and the
independent H-infinity norm), and printed beside the nominal gain (the cost of
reliability: alpha, ||K||_2 and the achieved norm at lambda = 1 and lambda_min). A
lambda_min with no common solution exits 1 naming the smallest feasible lambda_min.

Every LMI option is checked against its range before anything is solved (--max-gain in
[{max_gain[0]:g}, {max_gain[1]:g}], --decay-rate in [{decay_rate[0]:g}, {decay_rate[1]:g}] 1/s,
--effort-weight in [{effort_weight[0]:g}, {effort_weight[1]:g}], --alpha-slack 0 or in
[{alpha_slack[0]:g}, {alpha_slack[1]:g}], --feasibility-alpha in [{alpha[0]:g}, {alpha[1]:g}]);
a value outside exits 2. An infeasible request (e.g. --max-gain 1e-9) exits 1 with
'error: ...' naming the solver status; a numerical failure (e.g. --max-gain 1e12) names
the option that most likely caused it and the range that solves. How auvcas reads the
paper (every choice, value and inconsistency): docs/paper-reading.md.
""".format(**OPTION_RANGES)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``design`` sub-command to ``sub``."""
    p = sub.add_parser(
        "design",
        help=HELP,
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_scenario_argument(p, unless="--sweep")
    p.add_argument(
        "--surge",
        type=speed,
        default=None,
        metavar="U",
        help="surge speed U: m/s, or with a unit (3kn) (default: the vehicle's nominal "
        "speed, 2 for paper)",
    )
    add_vehicle_argument(p)
    add_extrapolation_argument(p)
    p.add_argument(
        "--max-gain",
        type=number,
        default=None,
        metavar="G",
        help="guaranteed bound on ||K||_2 (default 20)",
    )
    p.add_argument(
        "--decay-rate",
        type=number,
        default=None,
        metavar="R",
        help="closed-loop poles left of -R [1/s], R >= 0 (default 0.1)",
    )
    p.add_argument(
        "--effort-weight",
        type=number,
        default=None,
        metavar="RHO",
        help="rho of z = [C x; rho u], >= 0 (default 1; 0: the paper's z = C x)",
    )
    p.add_argument(
        "--alpha-slack",
        type=number,
        default=None,
        metavar="S",
        help="take alpha (1 + S) x its minimum, gain from a central point (default 0.05; "
        "0: the minimiser itself)",
    )
    p.add_argument(
        "--feasibility-alpha",
        type=number,
        default=None,
        metavar="A",
        help="paper mode: solve the printed LMI at alpha = A with no objective",
    )
    p.add_argument(
        "--sweep",
        default=None,
        metavar="effort-weight=LO:HI:N",
        help="trade-off study over N effort weights (all scenarios)",
    )
    p.add_argument(
        "--simulate", action="store_true", help="with --sweep: also run the missions (rk4)"
    )
    p.add_argument("--out", default=None, metavar="DIR", help="with --sweep: write tradeoff.*")
    p.add_argument(
        "--export",
        default=None,
        metavar="FILE.npz|FILE.mat",
        help="write the plant (A, B, C, D), the gain (K, T, K_x = K T) and the certified "
        "system (A_cl, B_w, C_z, D_zw) to FILE (.npz for numpy.load, .mat for MATLAB)",
    )
    p.add_argument(
        "--solver",
        choices=("CLARABEL", "SCS"),
        default="CLARABEL",
        help="cvxpy solver (default CLARABEL; SCS is a less accurate fallback)",
    )
    p.add_argument(
        "--plain",
        action="store_true",
        help="a gain for u = K x (no guidance coordinates; certified on A + B K)",
    )
    p.add_argument(
        "--reliable",
        action="store_true",
        help="one gain for every fin effectiveness lambda in [--effectiveness-min, 1]",
    )
    p.add_argument(
        "--effectiveness-min",
        type=positive,
        default=None,
        metavar="L",
        help="with --reliable: smallest effectiveness lambda_min in (0, 1] (default 0.3)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.set_defaults(func=run)


def _lmi_options(args: argparse.Namespace, case: str) -> LMIOptions:
    """The validated LMI options of the command line (ValueError naming the flag: exit 2)."""
    changes: dict = {"solver": args.solver}
    if args.max_gain is not None:
        changes["max_gain"] = args.max_gain
    if args.decay_rate is not None:
        changes["decay_rate"] = args.decay_rate
    if args.effort_weight is not None:
        changes["effort_weight"] = args.effort_weight
    if args.alpha_slack is not None:
        changes["alpha_slack"] = None if args.alpha_slack == 0 else args.alpha_slack
    if args.feasibility_alpha is not None:
        if args.alpha_slack is not None:
            raise ValueError("--alpha-slack goes with the minimisation, not --feasibility-alpha")
        changes.update(objective="feasibility", alpha=args.feasibility_alpha)
        for key, paper in (("max_gain", None), ("decay_rate", None), ("effort_weight", 0.0)):
            changes.setdefault(key, paper)
    return lmi_options(case, changes)


def _sweep(args: argparse.Namespace) -> int:

    from auvcas.design import policy as design
    from auvcas.studies.tradeoff import effort_sweep, parse_sweep

    try:
        weights = parse_sweep(args.sweep)
    except ValueError as exc:
        raise ValueError(f"--sweep: {exc}") from None
    if args.effort_weight is not None or args.feasibility_alpha is not None:
        raise ValueError("--sweep cannot be combined with --effort-weight or --feasibility-alpha")
    if args.scenario is not None:
        raise ValueError("--sweep designs all three scenarios; drop --scenario")
    # The scenario defaults are the same for all three scenarios (SCENARIO_DEFAULTS).
    opts = _lmi_options(args, design.SCENARIOS[0])
    sw = effort_sweep(weights, surge=args.surge, simulate=args.simulate, options=opts)
    if args.out is not None:
        sw.write(prepare_dir(args.out))
    if args.json:
        print_json(sw.to_dict())
    else:
        print(f"effort-weight trade-off at U = {args.surge:g} m/s (* = default rho)")
        print(sw.table())
        if args.out is not None:
            print(f"wrote {args.out}/tradeoff.json, {args.out}/tradeoff.png")
    return 0


def _reliable(args: argparse.Namespace, plant, vehicle_name: str) -> int:
    from auvcas.design.reliable import (
        DEFAULT_EFFECTIVENESS_MIN,
        design_reliable,
        reliability_cost,
    )

    if args.feasibility_alpha is not None or args.plain:
        raise ValueError("--reliable cannot be combined with --feasibility-alpha or --plain")
    lam_min = (
        DEFAULT_EFFECTIVENESS_MIN if args.effectiveness_min is None else args.effectiveness_min
    )
    if lam_min > 1.0:
        raise ValueError(f"--effectiveness-min must be in (0, 1], got {lam_min:g}")
    res = design_reliable(
        args.scenario, plant, effectiveness_min=lam_min, options=_lmi_options(args, args.scenario)
    )
    cost = reliability_cost(res, plant)
    if args.json:
        out = res.to_dict()
        out.update(vehicle=vehicle_name, cost=cost.to_dict())
        print_json(out)
        return 0
    print(
        f"vehicle {vehicle_name}, scenario {args.scenario}, surge U = {plant.surge:g} m/s, "
        f"{res.theorem}"
    )
    print(format_matrix("K", res.K))
    print(
        f"alpha = {res.alpha:.6g} (minimum {res.alpha_min:.6g}) for every lambda in "
        f"[{res.lambda_min:g}, 1]; ||K||_2 = {res.gain_norm:.4g}"
    )
    for lam, cert in res.vertices.items():
        print(
            f"vertex lambda = {lam:g}: certificate {'passed' if cert.passed else 'FAILED'}, "
            f"H-inf {cert.closed_loop_hinf:.6g}, max real part "
            f"{cert.loops[cert.loop].max_real_part:.4g} 1/s ({cert.loop}), "
            f"min LMI margin {cert.lmi_margin:.3e}"
        )
    d = res.dense
    print(
        f"dense check over {d.lambdas.size} lambda in [{res.lambda_min:g}, 1]: "
        f"{'passed' if d.passed else 'FAILED'}, worst H-inf {d.worst_hinf:.6g} <= alpha, "
        f"worst max real part {float(d.max_real.max()):.4g} 1/s"
    )
    print("cost of reliability (nominal = the scenario's usual gain, same options):")
    print(cost.table())
    return 0


def run(args: argparse.Namespace) -> int:
    """Run ``auvcas design``."""
    from auvcas.design import policy as design
    from auvcas.model.dynamics import DivingPlaneModel

    # Bad combinations raise ValueError: main() prints one line and exits 2.
    vehicle = vehicle_from_args(args)
    args.surge = args.surge or vehicle.nominal_speed
    check_speed_range(args, vehicle, [args.surge])
    if args.sweep is not None:
        if vehicle.name != "paper":
            raise ValueError("--sweep studies the paper's vehicle; drop --vehicle")
        return _sweep(args)
    if args.scenario is None:
        raise ValueError("the following arguments are required: --scenario (or give --sweep)")
    if args.out is not None or args.simulate:
        raise ValueError("--out and --simulate go with --sweep")
    if args.export is not None and not args.export.lower().endswith((".npz", ".mat")):
        raise ValueError(f"--export must end in .npz or .mat, got {args.export!r}")
    options = _lmi_options(args, args.scenario)  # before any solve

    if args.effectiveness_min is not None and not args.reliable:
        raise ValueError("--effectiveness-min goes with --reliable")
    plant = DivingPlaneModel(vehicle).linearize(surge=args.surge)
    if args.reliable:
        return _reliable(args, plant, vehicle.name)
    paper_mode = args.feasibility_alpha is not None
    res = design.design(
        args.scenario,
        plant,
        options,
        guidance=not args.plain,
        coordinates="x" if paper_mode else "e",
    )
    if args.export is not None:
        from auvcas.export.statespace import write_statespace

        write_statespace(args.export, plant, res, vehicle=vehicle.name)
    from auvcas.design.margins import design_margins

    margins = design_margins(plant, res)
    if args.json:
        out = res.to_dict()
        out.update(
            scenario=args.scenario,
            surge=plant.surge,
            vehicle=vehicle.name,
            point=list(plant.point),
            margins=margins.to_dict(),
        )
        print_json(out)
        return 0
    cert = res.certificate
    print(
        f"{vehicle.name}, scenario {args.scenario}, surge U = {plant.surge:g} m/s, point "
        f"(w, q, theta) = {tuple(round(v, 6) for v in plant.point)}, {res.theorem}"
    )
    print(f"coordinates: {res.extras.get('coordinates')}")
    print(
        f"solver {res.solver}: status {res.status}, objective {res.objective}, "
        f"{res.solve_time:.3f} s"
    )
    print(format_matrix("K", res.K))
    extra = "" if res.alpha_min is None else f" (minimum {res.alpha_min:.6g}, +{res.alpha_slack:g})"
    print(f"alpha = {res.alpha:.6g}{extra}, effort weight rho = {res.effort_weight:g}")
    print(
        f"  dynamic part ||C_z (sI - A_cl)^-1 B_w||_inf = {cert.hinf_dynamic:.6g}, "
        f"feedthrough ||D_zw|| = {cert.feedthrough_norm:.6g}"
    )
    print(f"beta = {'-' if res.beta is None else f'{res.beta:.6g}'}")
    print(
        f"certificate: {'passed' if cert.passed else 'FAILED'} for {cert.loop}; H-inf norm "
        f"{cert.closed_loop_hinf:.6g} <= alpha; ||K||_2 = {cert.gain_norm:.4g}"
        + ("" if res.max_gain is None else f" <= {res.max_gain:g}")
    )
    for name, chk in cert.loops.items():
        eig = ", ".join(f"{e.real:.4g}{e.imag:+.4g}j" for e in chk.eigenvalues)
        print(f"eigenvalues of {name}: {eig}")
    print(f"min LMI margin: {cert.lmi_margin:.3e}")
    sdm = res.extras.get("sampled_data_margin")
    if sdm is not None and sdm["min_stable_rate_hz"] is not None:
        servo = sdm["min_stable_rate_with_servo_hz"]
        print(
            f"sampled-data margin (ZOH, linearised running loop): stable above "
            f"{sdm['min_stable_rate_hz']:.3g} Hz, above "
            + ("none" if servo is None else f"{servo:.3g} Hz")
            + f" with a {sdm['servo_tau_s']:g}-s servo"
        )
    print(margins.summary() + " (python-control; disk margin balanced, sigma = 0)")
    if cert.sampled_delta_worst_hinf is not None:
        print(
            f"worst H-inf norm over {cert.sampled_delta_count} sampled Delta: "
            f"{cert.sampled_delta_worst_hinf:.6g}"
        )
    if args.export is not None:
        print(f"wrote {args.export}")
    return 0
