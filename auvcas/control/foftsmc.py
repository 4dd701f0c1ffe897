"""FOFTSMC: a fractional-order fast terminal sliding-mode pitch controller (docs/paper-reading.md).

The paper compares its H-infinity design with a FOFTSMC controller of its ref. [6], which is
not available to us; this module builds a *standard* one and says so.  The depth loop is the
guidance of Theorem 1 (Eq. 15); the pitch loop tracks the desired pitch ``theta_D`` with the
sliding variable ``s = e' + l1 D^(a-1) e + l2 D^(a-1) sig^g(e)``, ``e = theta - theta_D``, and
the reaching law ``s' = -k1 s - k2 sig^r(s) - eta tanh(s / phi)``, solved for the stern angle
from the model's pitch dynamics (Eq. 4).  The fractional integrals are Oustaloup filters
(:mod:`auvcas.control.fractional`) whose states join the closed-loop ODE, so every backend,
generated
C included, integrates them.  All numbers (gains, band, filter constants) enter through the
parameter vector ``p``; only the Oustaloup section count ``N`` shapes the graph.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from auvcas.control.base import (
    ControlContext,
    context_symbols,
    controller_layout,
    saturate,
)
from auvcas.control.fractional import (
    cascade_output,
    cascade_step,
    oustaloup_zpk,
    validate_band,
    validate_order,
)
from auvcas.control.guidance import depth_term, flow_angle
from auvcas.core._validate import finite_float, positive_float
from auvcas.core.layout import Layout

__all__ = [
    "FOFTSMC",
    "FOFTSMC_LAYOUT",
    "GAIN_FIELDS",
    "smooth_sig",
    "smooth_sig_derivative",
]

#: Fields of :class:`FOFTSMC` that follow the context block in ``p``, in this order
#: (``band`` contributes two entries, ``w_b`` then ``w_h``).
GAIN_FIELDS: tuple[str, ...] = (
    "a",
    "g",
    "r",
    "l1",
    "l2",
    "k1",
    "k2",
    "eta",
    "phi",
    "sig_eps",
    "tau_guidance",
    "tau_command",
    "band",
)

#: Layout of :class:`FOFTSMC`'s parameter vector: the context, then :data:`GAIN_FIELDS`.
FOFTSMC_LAYOUT = controller_layout(
    "foftsmc", [(name, 2 if name == "band" else 1) for name in GAIN_FIELDS]
)


def smooth_sig(x: Any, power: Any, eps: Any) -> Any:
    """Smooth ``sig^power(x) = |x|^power sign(x)``: ``x (x^2 + eps^2)^((power - 1)/2)``.

    Odd, smooth everywhere (no NaN at ``x = 0`` for ``power < 1``, unlike ``fabs(x)^power``
    whose derivative is infinite there), and within a relative ``(1 + eps^2/x^2)^((power-1)/2)``
    of the exact ``sig`` away from zero -- 0.2 % at ``|x| = 10 eps`` for power 0.6.  Its slope
    at zero is ``eps^(power - 1)``.  Works on floats, numpy arrays and CasADi symbols.
    """
    return x * (x * x + eps * eps) ** ((power - 1) / 2)


def smooth_sig_derivative(x: Any, power: Any, eps: Any) -> Any:
    """``d/dx`` of :func:`smooth_sig`: ``(x^2 + eps^2)^((power - 3)/2) (power x^2 + eps^2)``.

    Positive and bounded by ``eps^(power - 1)`` (attained at ``x = 0``) for ``0 < power < 1``.
    """
    return (x * x + eps * eps) ** ((power - 3) / 2) * (power * x * x + eps * eps)


@dataclass(frozen=True, kw_only=True)
class FOFTSMC:
    """Fractional-order fast terminal sliding-mode depth controller (docs/paper-reading.md).

    Not the paper's ref. [6] (unavailable): a standard FOFTSMC built for the comparison.

    * Guidance (Theorem 1, Eq. 15) with the flow-angle term low-passed:
      ``theta_R = theta_I tanh(K_z (z - z_D)) + sigma_f``,
      ``tau_guidance sigma_f' = atan(w / U) - sigma_f``.  Differentiating ``atan(w / U)``
      directly would put ``w'`` -- and so ``delta`` -- into ``e'`` (an algebraic loop).
    * Command filter (critically damped, natural frequency ``1 / tau_command``) producing
      ``theta_D``, ``theta_D'``, ``theta_D''`` from ``theta_R``.
    * Sliding variable ``s = e' + l1 D^(a-1) e + l2 D^(a-1) sig^g(e)``, ``e = theta - theta_D``;
      the fractional integrals ``D^(a-1)`` are Oustaloup filters of order ``a - 1`` on
      ``band`` with ``2 N + 1`` sections each; the derivatives of their outputs give the
      ``D^a`` terms of ``s'``.
    * Reaching law ``s' = -k1 s - k2 sig^r(s) - eta tanh(s / phi)`` solved for ``delta`` with
      the pitch dynamics ``q' = F_q(x, U) + G_q(U) delta`` of the model (Eq. 4), then
      saturated at the stern limit.

    ``sig`` is :func:`smooth_sig` with width ``sig_eps`` (so that ``d/dt sig^g(e)`` is finite
    at ``e = 0``); the boundary layer ``tanh(s / phi)`` replaces ``sign(s)``.  Neither switches,
    so the stern plane does not chatter at the integration step.

    How the defaults were chosen: the starting point of docs/paper-reading.md (a throw-away
    Grünwald-Letnikov prototype: ``a = 0.8, g = 0.6, r = 0.5, l1 = 1, l2 = 0.5, k1 = 1.5,
    k2 = 0.5, eta = 0.02, phi = 0.05``, guidance low-pass 2 s, command filter 0.5 s), kept
    after re-checking with the Oustaloup filters in all three scenarios (rk4, dt = 0.01 s,
    600 s): the 2, 6 and 2 m steps settle (2 % band) in 51, 57 and 47 s with overshoot
    below 0.08 % and end-of-step error below 0.03 %; the stern plane saturates at 25 deg only
    during the first 0.8 s; after each step's first 20 s it reverses only with the
    disturbance (about 57 times in 180 s at omega = 1 rad/s; never for the nominal plant).
    The pitch loop is much faster (s-dynamics ~ ``k1``, surface ``e' ~ -l1 D^(-0.2) e``) than
    the guidance's depth time constant ``1 / (U theta_I K_z) = 12.5 s``, which sets the
    settling time.  ``band = (1e-3, 1e2)`` rad/s keeps the fastest filter pole at ~53 rad/s
    (order -0.2), so RK4 at dt = 0.01 s is stable (``|lambda| dt < 2.78``).

    Parameters
    ----------
    a : float
        Fractional order of the surface, in (0, 1] (``a = 1``: integer-order surface).
    g : float
        Terminal exponent of the surface, in (0, 1).
    r : float
        Exponent of the fast terminal reaching term, in (0, 1).
    l1, l2 : float
        Surface gains [1/s^a], > 0.
    k1 : float
        Linear reaching gain [1/s], > 0.
    k2 : float
        Terminal reaching gain [(rad/s)^(1-r)/s], > 0.
    eta : float
        Switching (boundary-layer) gain [rad/s^2], > 0.
    phi : float
        Boundary-layer width of ``tanh(s / phi)`` [rad/s], > 0.
    sig_eps : float
        Smoothing width of ``sig`` [rad, or rad/s for ``sig^r(s)``], > 0.
    tau_guidance : float
        Time constant of the flow-angle low-pass [s], > 0.
    tau_command : float
        Command filter time constant ``1 / omega_n`` [s], > 0.
    band : tuple of float
        Oustaloup fitting band ``(w_b, w_h)`` [rad/s], increasing.
    N : int
        Oustaloup sections either side of the centre, >= 1 (structural: sets the state count).

    Examples
    --------
    >>> c = FOFTSMC()
    >>> c.n_states()
    25
    """

    name: ClassVar[str] = "foftsmc"
    a: float = 0.8
    g: float = 0.6
    r: float = 0.5
    l1: float = 1.0
    l2: float = 0.5
    k1: float = 1.5
    k2: float = 0.5
    eta: float = 0.02
    phi: float = 0.05
    sig_eps: float = 1e-3
    tau_guidance: float = 2.0
    tau_command: float = 0.5
    band: tuple[float, float] = (1e-3, 1e2)
    N: int = 5

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name in ("band", "N"):
                continue
            finite_float(f"FOFTSMC.{f.name}", getattr(self, f.name))
        if not 0.0 < self.a <= 1.0:
            raise ValueError(f"FOFTSMC.a must be in (0, 1], got {self.a!r}")
        for name in ("g", "r"):
            value = getattr(self, name)
            if not 0.0 < value < 1.0:
                raise ValueError(f"FOFTSMC.{name} must be in (0, 1), got {value!r}")
        for name in (
            "l1",
            "l2",
            "k1",
            "k2",
            "eta",
            "phi",
            "sig_eps",
            "tau_guidance",
            "tau_command",
        ):
            positive_float(f"FOFTSMC.{name}", getattr(self, name))
        band = validate_band("FOFTSMC.band", self.band)
        object.__setattr__(self, "band", band)
        validate_order("FOFTSMC.N", self.N)

    # ----------------------------------------------------------------- protocol
    @property
    def filter_order(self) -> int:
        """States per Oustaloup filter, ``2 N + 1``."""
        return 2 * self.N + 1

    def n_states(self) -> int:
        """Controller states: two Oustaloup filters, the guidance low-pass, the command filter."""
        return 2 * self.filter_order + 3

    def initial_state(self, x0: np.ndarray, ctx: ControlContext) -> np.ndarray:
        """Initial controller state for plant state ``x0 = (w, q, theta, z)``.

        Fractional integrals start with zero history (filter states 0); the flow-angle
        low-pass starts at ``atan(w0 / U)``; the command filter starts at the vehicle's own
        pitch and pitch rate (``theta_D = theta0``, ``theta_D' = q0``), so ``e(0) = e'(0) = 0``
        and ``s(0) = 0``: a bumpless start.
        """
        x0 = np.asarray(x0, dtype=float).reshape(-1)
        if x0.size != 4 or not np.all(np.isfinite(x0)):
            raise ValueError(f"x0 must be 4 finite numbers (w, q, theta, z), got {x0.tolist()!r}")
        xc = np.zeros(self.n_states())
        nf = self.filter_order
        xc[2 * nf] = np.arctan(x0[0] / ctx.surge)
        xc[2 * nf + 1] = x0[2]
        xc[2 * nf + 2] = x0[1]
        return xc

    def gains(self) -> dict[str, Any]:
        """The controller's own numbers by :data:`GAIN_FIELDS` name."""
        return {name: getattr(self, name) for name in GAIN_FIELDS}

    def layout(self) -> Layout:
        """:data:`FOFTSMC_LAYOUT`."""
        return FOFTSMC_LAYOUT

    def parameters(self, ctx: ControlContext) -> np.ndarray:
        """``p`` packed by :data:`FOFTSMC_LAYOUT` (context, then the gains)."""
        return FOFTSMC_LAYOUT.pack(ctx=ctx.context(), **self.gains())

    def law(self) -> ca.Function:
        """Control law ``law(t, x[4], xc[n], z_ref, U, p) -> (delta, xc_dot, theta_d)`` (SX).

        ``delta`` is the saturated stern angle [rad]; ``theta_d`` is the command-filtered
        desired pitch ``theta_D`` [rad] that the sliding surface tracks.  One graph per
        section count ``N`` (memoised).
        """
        return _law(self.N)

    def diagnostics(self) -> ca.Function:
        """Internal signals of the law, for analysis and plots.

        ``diagnostics(t, x, xc, z_ref, U, p) -> (s, delta_eq, e, e_dot, theta_d, theta_d_dot,
        theta_d_ddot, I1, I2)``: sliding variable [rad/s], unsaturated stern angle [rad],
        pitch error [rad] and its rate [rad/s], the command-filter outputs, and the
        fractional integrals ``D^(a-1) e`` and ``D^(a-1) sig^g(e)``.
        """
        sym = _symbolic(self.N)
        names = ["s", "delta_eq", "e", "e_dot", "theta_d", "theta_d_dot", "theta_d_ddot"]
        names += ["I1", "I2"]
        return ca.Function(
            "foftsmc_diagnostics",
            [sym["t"], sym["x"], sym["xc"], sym["z_ref"], sym["U"], sym["p"]],
            [sym[n] for n in names],
            ["t", "x", "xc", "z_ref", "U", "p"],
            names,
        )


@functools.cache
def _law(N: int) -> ca.Function:
    sym = _symbolic(N)
    return ca.Function(
        f"foftsmc_law_n{N}",
        [sym["t"], sym["x"], sym["xc"], sym["z_ref"], sym["U"], sym["p"]],
        [sym["delta"], sym["xc_dot"], sym["theta_d"]],
        ["t", "x", "xc", "z_ref", "U", "p"],
        ["delta", "xc_dot", "theta_d"],
    )


def _symbolic(N: int) -> dict[str, Any]:
    """The FOFTSMC graph for ``N`` Oustaloup sections either side (all numbers in ``p``)."""
    nf = 2 * N + 1
    n = 2 * nf + 3
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", 4)
    xc = ca.SX.sym("xc", n)
    z_ref = ca.SX.sym("z_ref")
    U = ca.SX.sym("U")
    p = ca.SX.sym("p", FOFTSMC_LAYOUT.size)
    pu = FOFTSMC_LAYOUT.unpack(p)
    c = context_symbols(pu.ctx, U)
    k = pu
    w_b, w_h = pu.band[0], pu.band[1]
    w, q, theta, z = x[0], x[1], x[2], x[3]
    xf1 = [xc[i] for i in range(nf)]
    xf2 = [xc[nf + i] for i in range(nf)]
    sigma_f, th_d, th_d_dot = xc[2 * nf], xc[2 * nf + 1], xc[2 * nf + 2]

    # Guidance (Eq. 15) with the flow angle low-passed, then the command filter.
    sigma_f_dot = (flow_angle(w, U) - sigma_f) / k["tau_guidance"]
    theta_r = depth_term(z, z_ref, c.theta_I, c.K_z) + sigma_f
    wn = 1.0 / k["tau_command"]
    th_d_ddot = wn**2 * (theta_r - th_d) - 2.0 * wn * th_d_dot

    # Pitch error and the fractional integrals D^(a-1) of e and sig^g(e).
    e = theta - th_d
    e_dot = q - th_d_dot
    zpk = oustaloup_zpk(k["a"] - 1.0, w_b, w_h, N)
    sg = smooth_sig(e, k["g"], k["sig_eps"])
    sg_dot = smooth_sig_derivative(e, k["g"], k["sig_eps"]) * e_dot
    xf1_dot, I1 = cascade_step(xf1, e, zpk)
    xf2_dot, I2 = cascade_step(xf2, sg, zpk)
    dI1 = cascade_output(xf1_dot, e_dot, zpk)  # ~ D^a e
    dI2 = cascade_output(xf2_dot, sg_dot, zpk)  # ~ D^a sig^g(e)

    # Sliding variable and reaching law solved for delta with q' = F_q + G_q delta (Eq. 4).
    s = e_dot + k["l1"] * I1 + k["l2"] * I2
    s_dot_target = (
        -k["k1"] * s
        - k["k2"] * smooth_sig(s, k["r"], k["sig_eps"])
        - k["eta"] * ca.tanh(s / k["phi"])
    )
    F_q = c.drift(x[:3])[1]
    G_q = c.G[1]
    delta_eq = (s_dot_target - F_q + th_d_ddot - k["l1"] * dI1 - k["l2"] * dI2) / G_q
    delta = saturate(delta_eq, c.stern_limit)

    xc_dot = ca.vertcat(*xf1_dot, *xf2_dot, sigma_f_dot, th_d_dot, th_d_ddot)
    return {
        "t": t,
        "x": x,
        "xc": xc,
        "z_ref": z_ref,
        "U": U,
        "p": p,
        "delta": delta,
        "xc_dot": xc_dot,
        "theta_d": th_d,
        "s": s,
        "delta_eq": delta_eq,
        "e": e,
        "e_dot": e_dot,
        "theta_d_dot": th_d_dot,
        "theta_d_ddot": th_d_ddot,
        "I1": I1,
        "I2": I2,
    }
