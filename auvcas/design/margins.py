"""Classical loop margins of a state-feedback design, broken at the plant input.

The loop is cut at the stern-plane command ``delta`` (the plant input): with the gain applied
as ``u = K_x x`` (``K_x = K T`` for a gain in guidance-error coordinates, ``K`` otherwise) the
return ratio is ``L(s) = -K_x (sI - A)^-1 B`` (negative-feedback convention, so the
closed-loop poles are those of ``A + B K_x``), ``S = (1 + L)^-1`` and ``T = 1 - S``.

* Gain and phase margins (and their crossover frequencies) from
  ``control.stability_margins`` (python-control).
* The balanced (symmetric, ``sigma = 0``) disk margin of Seiler, Packard and Gahinet,
  "An introduction to disk margins", IEEE Control Systems Magazine 40(5), 2020, Eq. (9):
  ``alpha = 1 / ||S - (1 - sigma)/2||_inf = 1 / ||S - 1/2||_inf = 2 / ||S - T||_inf``;
  the loop tolerates any simultaneous gain and phase change inside the disk, i.e. gains in
  ``[(2 - alpha)/(2 + alpha), (2 + alpha)/(2 - alpha)]`` and phases within
  ``+-2 atan(alpha/2)``.
* The peaks ``||S||_inf`` and ``||T||_inf``.

The H-infinity norms come from :func:`auvcas.design.certificate.hinf_norm` (Hamiltonian level
sets) on the realisations ``S = (A + B K_x, B, K_x, 1)`` and ``T = (A + B K_x, B, -K_x, 0)``.
The linear loop is the one the certificate checks; the nonlinear controller's guidance and
cancellation terms are not in it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvcas.design.certificate import hinf_norm

__all__ = ["LOOP_BREAK", "LoopMargins", "design_margins", "lqi_margins", "loop_margins"]

#: Gain margins above this (a factor of 1e9, 180 dB) are round-off crossings found by
#: python-control where the phase of L only tends to -180 deg as w -> inf: reported as inf.
_GM_INF = 1e9

#: Where the loop is broken, as printed beside every margin.
LOOP_BREAK = "plant input (stern-plane angle delta)"


@dataclass(frozen=True)
class LoopMargins:
    """Margins of ``L(s) = -K_x (sI - A)^-1 B`` at the plant input.

    Attributes
    ----------
    gain_margin : float
        Gain margin (factor, not dB) of python-control: ``inf`` when the Nyquist plot never
        crosses the negative real axis; below 1 for an open-loop unstable plant whose loop
        goes unstable when the gain is *reduced* by that factor.
    gain_margin_db : float
        ``20 log10(gain_margin)`` [dB].
    phase_margin_deg : float
        Phase margin [deg]; ``inf`` when ``|L|`` never crosses 1.
    gain_crossover : float
        Frequency of the phase margin [rad/s] (NaN when none).
    phase_crossover : float
        Frequency of the gain margin [rad/s] (NaN when none).
    disk_margin : float
        Balanced disk margin ``alpha = 1 / ||S - 1/2||_inf`` (module docstring).
    disk_gain_margin : tuple of float
        Gain interval ``((2 - alpha)/(2 + alpha), (2 + alpha)/(2 - alpha))`` it guarantees
        (upper end ``inf`` when ``alpha >= 2``).
    disk_phase_margin_deg : float
        Phase ``2 atan(alpha / 2)`` [deg] it guarantees.
    peak_S : float
        ``||S||_inf``.
    peak_T : float
        ``||T||_inf``.
    loop_break : str
        Where the loop is broken (:data:`LOOP_BREAK`).
    loop : str
        The loop's name, e.g. ``"A + B K T"``.
    stable : bool
        Whether ``A + B K_x`` is Hurwitz.  For an unstable loop the figures above describe
        no robustness (the disk margin is 0 and the peaks are infinite).
    """

    gain_margin: float
    gain_margin_db: float
    phase_margin_deg: float
    gain_crossover: float
    phase_crossover: float
    disk_margin: float
    disk_gain_margin: tuple[float, float]
    disk_phase_margin_deg: float
    peak_S: float
    peak_T: float
    loop_break: str
    loop: str
    stable: bool = True

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of every field (infinite or NaN values become ``null`` in the
        strict JSON the package writes)."""
        return {
            "gain_margin": self.gain_margin,
            "gain_margin_db": self.gain_margin_db,
            "phase_margin_deg": self.phase_margin_deg,
            "gain_crossover_rad_s": self.gain_crossover,
            "phase_crossover_rad_s": self.phase_crossover,
            "disk_margin": self.disk_margin,
            "disk_gain_margin": list(self.disk_gain_margin),
            "disk_phase_margin_deg": self.disk_phase_margin_deg,
            "peak_S": self.peak_S,
            "peak_T": self.peak_T,
            "loop_break": self.loop_break,
            "loop": self.loop,
            "stable": self.stable,
        }

    def summary(self) -> str:
        """One line: GM, PM, disk margin and the peaks, with the loop-breaking point."""

        def num(x: float, fmt: str) -> str:
            return "inf" if math.isinf(x) else format(x, fmt)

        if not self.stable:
            return f"margins of {self.loop} at the {self.loop_break}: none, the loop is unstable"
        lo, hi = self.disk_gain_margin
        gm = f"{num(self.gain_margin_db, '.3g')} dB"
        if self.gain_margin < 1:  # open-loop unstable: the margin is a gain reduction
            gm += f" (unstable below {self.gain_margin:.3g} x the gain)"
        return (
            f"margins of {self.loop} at the {self.loop_break}: gain margin "
            f"{gm}, phase margin "
            f"{num(self.phase_margin_deg, '.3g')} deg, disk margin {self.disk_margin:.3g} "
            f"(gain {lo:.3g}-{num(hi, '.3g')}, phase +-{self.disk_phase_margin_deg:.3g} deg), "
            f"peak |S| {self.peak_S:.3g}, peak |T| {self.peak_T:.3g}"
        )


def loop_margins(A: Any, B: Any, K_x: Any, *, loop: str = "A + B K") -> LoopMargins:
    """Margins of the state-feedback loop ``u = K_x x`` on ``x' = A x + B u``, cut at ``u``.

    Parameters
    ----------
    A : array_like, shape (n, n)
        Plant state matrix [1/s].
    B : array_like, shape (n, 1)
        Plant input matrix (one input: the stern-plane angle [rad]).
    K_x : array_like, shape (1, n)
        State-feedback gain in the plant's coordinates [rad per state unit]; ``A + B K_x``
        should be Hurwitz (the margins of an unstable loop mean nothing and are not
        guarded here).
    loop : str
        The loop's name for the output.

    Returns
    -------
    LoopMargins

    Examples
    --------
    >>> m = loop_margins([[0.0]], [[1.0]], [[-1.0]])   # L = 1/s
    >>> round(m.phase_margin_deg, 6), round(m.disk_margin, 6)
    (90.0, 2.0)
    """
    import control

    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    K = np.atleast_2d(np.asarray(K_x, dtype=float))
    if B.shape[1] != 1 or K.shape != (1, A.shape[0]):
        raise ValueError(
            f"loop_margins needs one input: B (n, 1) and K_x (1, n), got {B.shape}, {K.shape}"
        )
    L = control.ss(A, B, -K, np.zeros((1, 1)))
    # python-control returns (gm, pm, sm, wpc, wgc, wms): the gain margin at the phase
    # crossover wpc, the phase margin [deg] at the gain crossover wgc, the stability margin
    # min |1 + L| at wms; inf / nan when there is no crossing
    gm, pm, _sm, wpc, wgc, _wms = control.stability_margins(L)
    if gm > _GM_INF:  # a round-off "crossing" where the phase only tends to -180 deg
        gm, wpc = math.inf, math.nan
    Acl = A + B @ K
    stable = bool(np.linalg.eigvals(Acl).real.max() < 0)
    S_peak = hinf_norm(Acl, B, K, np.ones((1, 1)))
    T_peak = hinf_norm(Acl, B, -K, np.zeros((1, 1)))
    alpha = 1.0 / hinf_norm(Acl, B, K, np.full((1, 1), 0.5))
    hi = math.inf if alpha >= 2 else (2 + alpha) / (2 - alpha)
    return LoopMargins(
        gain_margin=float(gm),
        gain_margin_db=float(20 * math.log10(gm)) if gm > 0 else -math.inf,
        phase_margin_deg=float(pm),
        gain_crossover=float(wgc),
        phase_crossover=float(wpc),
        disk_margin=float(alpha),
        disk_gain_margin=(max(0.0, (2 - alpha) / (2 + alpha)), hi),
        disk_phase_margin_deg=math.degrees(2 * math.atan(alpha / 2)),
        peak_S=float(S_peak),
        peak_T=float(T_peak),
        loop_break=LOOP_BREAK,
        loop=loop,
        stable=stable,
    )


def design_margins(plant: Any, result: Any, *, T: Any = None) -> LoopMargins:
    """:func:`loop_margins` of a design on its plant, in the loop its gain runs in.

    Parameters
    ----------
    plant : LinearPlant
        The design plant (``A``, ``B``).
    result : SynthesisResult
        The design; its gain acts as ``u = K T x`` with ``T = result.T`` (guidance-error
        coordinates, loop ``A + B K T``), or ``u = K x`` when ``result.T`` is None.
    T : array_like, optional
        Coordinates to use instead of ``result.T`` (e.g. the guidance transform for a gain
        designed for ``u = K x`` but run by the guided controller).
    """
    K = np.atleast_2d(np.asarray(result.K, dtype=float))
    T = result.T if T is None else T
    if T is None:
        return loop_margins(plant.A, plant.B, K, loop="A + B K")
    return loop_margins(plant.A, plant.B, K @ np.asarray(T, dtype=float), loop="A + B K T")


def lqi_margins(A_a: Any, B_a: Any, K: Any) -> LoopMargins:
    """Margins of an LQR/LQI loop ``u = -K s`` on ``s' = A_a s + B_a u``, cut at ``u``.

    ``A_a, B_a, K`` as in :class:`auvcas.control.lqr.LQRDesign` (the sign convention of
    ``control.lqr``).
    """
    return loop_margins(A_a, B_a, -np.atleast_2d(np.asarray(K, dtype=float)),
                        loop="A_a - B_a K (LQI)")  # fmt: skip
