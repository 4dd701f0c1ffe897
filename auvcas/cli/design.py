"""``auvcas design``: a certified H-infinity state-feedback gain for one paper scenario."""

from __future__ import annotations

import argparse

from auvcas.cli._common import finite, format_matrix, positive, print_json

HELP = "synthesise a certified H-infinity gain K (LMI of Theorem 3 or 4) for a scenario"

DESCRIPTION = """\
Solve the scenario's LMI (cvxpy + Clarabel) at surge speed U and print the gain K of
u = K e, alpha, beta and the certificate recomputed in numpy (LMI margins, closed-loop
eigenvalues, ||K||_2, closed-loop H-infinity norm by an independent Hamiltonian method,
and for 'uncertain' the norm on sampled Delta).

  nominal    Theorem-3 LMI (Eq. 21) with D_i = B, D_o = 0
  perturbed  Theorem 3, Eq. 21, with our D_i, D_o (g1 = g2 = 0.01, eps = 0.001, W_u = 0.01)
  uncertain  Theorem 4, Eq. 24 (last block -beta I), M = I and N as printed

Defaults: --max-gain 20 (an LMI constraint guaranteeing ||K||_2 <= 20; the paper's gains
have ||K||_2 of about 17 to 28; without a bound the minimisation of alpha drives ||K|| to
~1e6), decay rate 0.1 1/s (closed-loop poles left of -0.1), and the design is made in the
guidance-error coordinates e = (w, q, theta - w/U), because theta_D contains atan(w/U):
gains designed on (A, B) alone do not stabilise the loop the controller actually closes.
An infeasible request (e.g. --max-gain 1e-9) exits 1 with 'error: ...' naming the solver
status.
"""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``design`` sub-command to ``sub``."""
    p = sub.add_parser(
        "design",
        help=HELP,
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--scenario",
        choices=("nominal", "perturbed", "uncertain"),
        required=True,
        help="paper scenario",
    )
    p.add_argument(
        "--surge", type=positive, default=2.0, metavar="U", help="surge speed U [m/s] (default 2)"
    )
    p.add_argument(
        "--max-gain",
        type=positive,
        default=None,
        metavar="G",
        help="guaranteed bound on ||K||_2 (default 20)",
    )
    p.add_argument(
        "--decay-rate",
        type=finite,
        default=None,
        metavar="R",
        help="closed-loop poles left of -R [1/s], R >= 0 (default 0.1)",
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
        help="design on (A, B) as given, without the guidance-error coordinates",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``auvcas design``."""
    from auvcas import lmi
    from auvcas.model import DivingPlaneModel
    from auvcas.vehicle import paper_vehicle

    plant = DivingPlaneModel(paper_vehicle()).linearize(surge=args.surge)
    res = lmi.design(
        args.scenario,
        plant,
        max_gain=args.max_gain,
        decay_rate=args.decay_rate,
        solver=args.solver,
        guidance=not args.plain,
    )
    if args.json:
        out = res.to_dict()
        out.update(scenario=args.scenario, surge=plant.surge)
        print_json(out)
        return 0
    cert = res.certificate
    print(f"scenario {args.scenario}, surge U = {plant.surge:g} m/s, {res.theorem}")
    print(f"coordinates: {res.extras.get('coordinates')}")
    print(f"solver {res.solver}: status {res.status}, {res.solve_time:.3f} s")
    print(format_matrix("K", res.K))
    print(f"alpha = {res.alpha:.6g}")
    print(f"beta = {'-' if res.beta is None else f'{res.beta:.6g}'}")
    print(
        f"certificate: {'passed' if cert.passed else 'FAILED'}; closed-loop H-inf norm "
        f"{cert.closed_loop_hinf:.6g} <= alpha; ||K||_2 = {cert.gain_norm:.4g}"
        + ("" if res.max_gain is None else f" <= {res.max_gain:g}")
    )
    eig = ", ".join(f"{e.real:.4g}{e.imag:+.4g}j" for e in cert.eigenvalues)
    print(f"closed-loop eigenvalues: {eig}")
    print(f"min LMI margin: {cert.lmi_margin:.3e}")
    if cert.sampled_delta_worst_hinf is not None:
        print(
            f"worst H-inf norm over {cert.sampled_delta_count} sampled Delta: "
            f"{cert.sampled_delta_worst_hinf:.6g}"
        )
    return 0
