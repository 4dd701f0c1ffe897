"""Scenario design policy: which LMI, which disturbance, which defaults, which coordinates.

:mod:`auvcas.design.lmi` holds Theorems 2-4 and knows nothing of scenarios or guidance; this module
chooses for each paper scenario (docs/paper-reading.md) the theorem and its data, and applies the
documented defaults (:data:`~auvcas.design.options.SCENARIO_DEFAULTS`, as
:class:`~auvcas.design.options.LMIOptions` from ``LMIOptions.for_scenario``):

- ``"nominal"``: Theorem 3 (Eq. 21) with ``D_i = B``, ``D_o = 0``;
  ``"perturbed"``: Theorem 3 with :class:`~auvcas.model.disturbance.DisturbanceModel` ``D_i, D_o``;
  ``"uncertain"``: Theorem 4 (Eq. 24) with those and
  :class:`~auvcas.model.disturbance.UncertaintyModel` ``M, N``.
- ``max_gain = 20``: a guaranteed bound on ``||K||_2``, of the size of the paper's printed
  gains; ``decay_rate = 0.1`` 1/s: a guard at low speeds.
- ``effort_weight = 1`` (:data:`DEFAULT_EFFORT_WEIGHT`): the performance output is
  ``z = [C x; rho u]``.  With the paper's ``z = C x`` and ``D_o = (0, W_u, 0)`` alpha is
  >= 99 % feedthrough (``||D_o|| = W_u = 0.01``) and minimising it just drives ``||K||_2``
  onto ``max_gain``; weighting the stern-plane angle gives the gain something to trade.
- ``alpha_slack = 0.05`` (:data:`DEFAULT_ALPHA_SLACK`): alpha is taken 5 % above its
  minimum and the gain is the central point a feasibility solve finds there
  (:mod:`auvcas.design.lmi`, "Centring"), because the minimiser itself rides the gain
  bound whatever rho.
- rho = 1 is the smallest round value for which the trade-off study
  (:func:`auvcas.studies.tradeoff.effort_sweep`) finds the gain bound inactive in all
  three scenarios, with little cost in settling time.
  ``LMIOptions.for_scenario(case, effort_weight=0, alpha_slack=None)`` restores the
  paper's Eq. 21 / 24 minimiser.
- The measurements behind these choices are in docs/design-notes.md.
- Guidance-error coordinates (``guidance=True``): the controller (Eqs. 9-10) feeds back
  ``e = (w, q, theta - theta_D)`` and ``theta_D`` contains ``atan(w / U)`` (Theorem 1), so
  the loop it actually closes is ``A + B K T`` with :func:`guidance_transform`
  ``T = [[1, 0, 0], [0, 1, 0], [-1/U, 0, 1]]``.  Gains designed on (A, B) alone (min-alpha
  at the gain bound) leave ``A + B K T`` unstable at every realistic size, so the LMIs are
  solved for the plant in e-coordinates and the certificate is about that loop.
  ``coordinates="x"`` solves the LMI as printed, on (A, B), but still rejects a gain whose
  ``A + B K T`` is not Hurwitz; ``guidance=False`` is a gain for ``u = K x`` (certified on
  ``A + B K``, no guidance at all).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Literal

import numpy as np

from auvcas.core._deprecate import renamed_keyword
from auvcas.core._validate import positive_float
from auvcas.core.errors import SynthesisError
from auvcas.core.names import SCENARIO_NAMES, ScenarioName
from auvcas.design import lmi
from auvcas.design.lmi import SynthesisResult
from auvcas.design.options import (
    DEFAULT_ALPHA_SLACK,
    DEFAULT_EFFORT_WEIGHT,
    SCENARIO_DEFAULTS,
    LMIOptions,
)
from auvcas.design.running_loop import (
    UNSTABLE_RUNNING_LOOP,
    RunningLoopGuidance,
    max_stable_period,
    running_loop_check,
    running_loop_system,
)
from auvcas.model.actuator import DEFAULT_TAU
from auvcas.model.disturbance import DisturbanceModel, UncertaintyModel

__all__ = [
    "DEFAULT_ALPHA_SLACK",
    "LMIOptions",
    "DEFAULT_EFFORT_WEIGHT",
    "SCENARIOS",
    "SCENARIO_DEFAULTS",
    "design",
    "guidance_transform",
    "scenario_data",
]

#: Scenario names accepted by :func:`design`.
SCENARIOS: tuple[str, ...] = SCENARIO_NAMES


def guidance_transform(n: int, surge: float) -> np.ndarray:
    """``T`` with ``e = T x = (w, q, theta - w/U)``: the linearised guidance error (Theorem 1).

    ``theta_D = theta_I tanh(K_z z_E) + atan(w/U)``; its w-dependent part linearises to
    ``w / U``, so the feedback ``u = K e`` closes ``A + B K T``.

    Parameters
    ----------
    n : int
        State dimension (must be 3: w, q, theta).
    surge : float
        Surge speed U [m/s], > 0.

    Returns
    -------
    numpy.ndarray, shape (3, 3)

    Examples
    --------
    >>> guidance_transform(3, 2.0)[2].tolist()
    [-0.5, 0.0, 1.0]
    """
    if n != 3:
        raise ValueError(f"guidance coordinates need the 3-state (w, q, theta) plant, got n = {n}")
    U = positive_float("surge", surge)
    return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0 / U, 0.0, 1.0]])


@renamed_keyword("scenario", "case")
def scenario_data(
    case: ScenarioName | str, plant: Any, *, disturbance: Any = None, uncertainty: Any = None
) -> dict[str, np.ndarray]:
    """The LMI data of a scenario: ``Di, Do`` (and ``M, N`` for "uncertain").

    ``"nominal"``: ``D_i = B``, ``D_o = 0``; otherwise ``DisturbanceModel()`` (or
    ``disturbance``) ``.Di, .Do``; ``"uncertain"`` adds ``UncertaintyModel()`` (or
    ``uncertainty``) ``.M, .N``.
    """

    _check_scenario(case)
    if case == "nominal":
        B = np.asarray(plant.B, dtype=float)
        return {"Di": B, "Do": np.zeros((np.asarray(plant.C).shape[0], B.shape[1]))}
    dist = DisturbanceModel() if disturbance is None else disturbance
    out = {"Di": np.asarray(dist.Di, dtype=float), "Do": np.asarray(dist.Do, dtype=float)}
    if case == "uncertain":
        unc = UncertaintyModel() if uncertainty is None else uncertainty
        out.update(M=np.asarray(unc.M, dtype=float), N=np.asarray(unc.N, dtype=float))
    return out


def _check_scenario(case: ScenarioName | str) -> None:
    if case not in SCENARIOS:
        raise ValueError(f"scenario must be one of {list(SCENARIOS)}, got {case!r}")


@renamed_keyword("scenario_name", "case")
def design(
    case: ScenarioName | str,
    plant: Any,
    options: LMIOptions | None = None,
    *,
    disturbance: Any = None,
    uncertainty: Any = None,
    guidance: bool = True,
    coordinates: Literal["e", "x"] = "e",
    guidance_law: Any = None,
) -> SynthesisResult:
    """Certified gain of a paper scenario with the documented defaults (module docstring).

    Parameters
    ----------
    case : {"nominal", "perturbed", "uncertain"}
        Paper scenario (docs/paper-reading.md).
    plant : LinearPlant
        Design plant (e.g. ``model.linearize(surge=2.0)``); ``plant.surge`` is needed when
        ``guidance=True``.
    options : LMIOptions, optional
        The LMI options; default ``LMIOptions.for_scenario(case)`` (module
        docstring).  Variants: ``LMIOptions.for_scenario(name, max_gain=40.0)`` or
        :func:`dataclasses.replace`; paper mode: ``LMIOptions(objective="feasibility",
        alpha=...)`` with ``coordinates="x"``.
    disturbance : DisturbanceModel, optional
        Disturbance data (default ``DisturbanceModel()``).
    uncertainty : UncertaintyModel, optional
        Uncertainty data (default ``UncertaintyModel()``).
    guidance : bool
        True (default): the gain acts on the guidance error ``e = T x`` and its running loop
        is ``A + B K T`` (``T = guidance_transform(3, plant.surge)``).  False: a gain for
        ``u = K x`` (loop ``A + B K``), the paper's reading.
    coordinates : {"e", "x"}
        With ``guidance=True``: solve the LMI in e-coordinates (default; the certified
        system is ``A + B K T``) or on (A, B) as printed (certified system ``A + B K``,
        and ``A + B K T`` must be Hurwitz or the design is rejected with status
        ``"unstable-running-loop"``).
    guidance_law : object with ``theta_I`` [rad] and ``K_z`` [1/m], optional
        The guidance the gain will fly with (e.g. a ``Guidance``; default
        :class:`~auvcas.design.running_loop.RunningLoopGuidance`, the simulation's).  With
        ``guidance=True`` the running loop ``(w, q, theta, z)`` with this guidance closed
        (:mod:`auvcas.design.running_loop`) must be Hurwitz at the design point, or the
        design is refused with status ``"unstable-running-loop"``; its check is in
        ``certificate.loops`` under that loop's name.

    Returns
    -------
    SynthesisResult
        Its ``certificate.system`` is the certified loop; ``certificate.loops`` has both
        ``"A + B K"`` and (with guidance) ``"A + B K T"``.  ``extras`` carries
        ``scenario``, ``coordinates`` and ``guidance_surge``.

    Raises
    ------
    ValueError
        Unknown scenario or coordinates (bad option values are refused by
        :class:`~auvcas.design.options.LMIOptions` itself).
    SynthesisError
        Infeasible / not optimal / uncontrollable / failed certificate (``.status``).
    """
    _check_scenario(case)
    if coordinates not in ("e", "x"):
        raise ValueError(f"coordinates must be 'e' or 'x', got {coordinates!r}")
    if options is None:
        options = LMIOptions.for_scenario(case)
    elif not isinstance(options, LMIOptions):
        raise TypeError(f"options must be an LMIOptions, got {type(options).__name__}")
    coords: dict[str, Any] = {}
    data = scenario_data(case, plant, disturbance=disturbance, uncertainty=uncertainty)
    surge = None
    if guidance:
        surge = getattr(plant, "surge", None)
        if surge is None:
            raise ValueError("design(guidance=True) needs plant.surge (a LinearPlant)")
        coords["T"] = guidance_transform(np.asarray(plant.A).shape[0], surge)
        coords["transform_plant"] = coordinates == "e"
    if case == "nominal":
        res = lmi.synthesize_nominal(plant, options, **coords)
    elif case == "perturbed":
        res = lmi.synthesize_perturbed(plant, data["Di"], data["Do"], options, **coords)
    else:
        res = lmi.synthesize_uncertain(
            plant, data["Di"], data["Do"], data["M"], data["N"], options, **coords
        )
    if not guidance:
        label = "x = (w, q, theta), u = K x"
    elif coordinates == "e":
        label = f"e = (w, q, theta - w/U), U = {surge:g} m/s (LMI solved in e)"
    else:
        label = f"u = K e, e = (w, q, theta - w/U), U = {surge:g} m/s (LMI solved in x, as printed)"
    res.extras.update(scenario=case, coordinates=label, guidance_surge=surge)
    if guidance:
        res = _with_running_loop(res, plant, RunningLoopGuidance.of(guidance_law))
    return res


def _with_running_loop(
    res: SynthesisResult, plant: Any, guidance_law: RunningLoopGuidance
) -> SynthesisResult:
    """``res`` with the running loop's check in its certificate; refused when not Hurwitz."""
    cert = res.certificate
    sys_ = cert.system
    run = running_loop_system(
        plant, res.K, sys_.B_w, sys_.C_z, sys_.D_zw,
        effort_weight=res.effort_weight, guidance=guidance_law,
    )  # fmt: skip
    chk = running_loop_check(run)
    loops = {**cert.loops, chk.name: chk}
    failures = cert.failures
    if not chk.hurwitz:
        eig = ", ".join(f"{e.real:.4g}{e.imag:+.4g}j" for e in chk.eigenvalues)
        failures = (
            *failures,
            f"{chk.name} not Hurwitz: max real part {chk.max_real_part:.4g} 1/s "
            f"(eigenvalues {eig}; theta_I = {guidance_law.theta_I:g} rad, "
            f"K_z = {guidance_law.K_z:g} 1/m)",
        )
    cert = dataclasses.replace(cert, loops=loops, stable=cert.stable and chk.hurwitz,
                               failures=failures)  # fmt: skip
    if not chk.hurwitz:
        raise SynthesisError(
            f"{res.theorem}: status '{UNSTABLE_RUNNING_LOOP}': "
            + "; ".join(failures)
            + f"; K = {np.round(np.asarray(res.K).ravel(), 4).tolist()}",
            status=UNSTABLE_RUNNING_LOOP,
            theorem=res.theorem,
        )
    res = dataclasses.replace(res, certificate=cert)
    T_ideal = max_stable_period(plant, res.K, guidance_law)
    T_servo = max_stable_period(plant, res.K, guidance_law, servo_tau=DEFAULT_TAU)
    res.extras.update(
        running_loop_guidance={"theta_I": guidance_law.theta_I, "K_z": guidance_law.K_z},
        sampled_data_margin={
            "max_stable_period_s": T_ideal,
            "min_stable_rate_hz": 1.0 / T_ideal if T_ideal > 0 else None,
            "servo_tau_s": DEFAULT_TAU,
            "max_stable_period_with_servo_s": T_servo,
            "min_stable_rate_with_servo_hz": 1.0 / T_servo if T_servo > 0 else None,
            "rule": "zero-order hold of delta = K E x_k on the linearised running loop, no "
            "computation delay; stable while the discrete loop's spectral radius < 1",
        },
    )
    return res
