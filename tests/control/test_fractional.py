"""Oustaloup's fractional operator against closed forms (paper-reading).

Truth sources: the Riemann-Liouville closed forms ``D^0.5 t = 2 sqrt(t/pi)``,
``D^-0.5 1 = 2 sqrt(t/pi)`` and ``D^-0.2 1 = t^0.2 / Gamma(1.2)``; the frequency response
``(j w)^alpha``; the Oustaloup corner-frequency formula; RK4's stability polynomial.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from scipy import signal
from scipy.special import gamma

from auvcas.control.fractional import (
    OustaloupFilter,
    cascade_output,
    cascade_step,
    oustaloup_zpk,
)

T = np.linspace(0.0, 20.0, 20001)  # 1 ms samples; halving it changes the errors below < 1e-9
WINDOW = T >= 0.5  # t in [0.5, 20] s <-> frequencies ~[0.05, 2] rad/s, well inside the band

# Time-domain tolerance: 1 % relative.  The approximation error of the default band
# (1e-3..1e2 rad/s, N = 5) over t in [0.5, 20] s was measured at 0.63 % (D^0.5 t and
# D^-0.5 1, worst at t = 20 s where the low corner starts to tell) and 0.32 % (D^-0.2 1);
# paper-reading quotes ~0.6 %.  Before t ~ 0.5 s the missing decades above w_h dominate
# (2.5 % at t = 0.1 s), hence the window.
REL_TOL_TIME = 0.01


def _max_rel_err(y: np.ndarray, ref: np.ndarray) -> float:
    return float(np.max(np.abs(y[WINDOW] - ref[WINDOW]) / np.abs(ref[WINDOW])))


def test_half_derivative_of_ramp():
    f = OustaloupFilter(alpha=0.5)
    ref = 2.0 * np.sqrt(T / math.pi)
    assert _max_rel_err(f.response(T, T), ref) < REL_TOL_TIME


@pytest.mark.slow
def test_half_integral_of_step():
    f = OustaloupFilter(alpha=-0.5)
    ref = 2.0 * np.sqrt(T / math.pi)
    assert _max_rel_err(f.response(T, np.ones_like(T)), ref) < REL_TOL_TIME


@pytest.mark.slow
def test_fractional_integral_of_order_0p2_of_step():
    """The operator FOFTSMC uses (a - 1 = -0.2)."""
    f = OustaloupFilter(alpha=-0.2)
    ref = T**0.2 / gamma(1.2)
    assert _max_rel_err(f.response(T, np.ones_like(T)), ref) < REL_TOL_TIME


def test_narrow_band_fails_the_same_check():
    """The time-domain check discriminates: a band starting at 0.1 rad/s misses t ~ 20 s."""
    f = OustaloupFilter(alpha=0.5, band=(1e-1, 1e2))
    ref = 2.0 * np.sqrt(T / math.pi)
    assert _max_rel_err(f.response(T, T), ref) > 5 * REL_TOL_TIME


@pytest.mark.parametrize("alpha", [0.5, -0.5, -0.2, 0.8, 1.0])
@pytest.mark.parametrize(
    ("decades_in", "phase_deg_per_alpha", "mag_per_alpha"), [(1, 6.0, 6e-3), (2, 0.75, 1e-3)]
)
def test_frequency_response_inside_band(alpha, decades_in, phase_deg_per_alpha, mag_per_alpha):
    """|G(jw)| and arg G(jw) vs (jw)^alpha, ``decades_in`` decades inside each corner.

    The finite band bends the phase near its corners by about ``|alpha| atan(w / w_h)``
    (the sections missing above w_h; mirror image at w_b): ``|alpha| 5.71 deg`` one decade
    inside, ``|alpha| 0.57 deg`` two decades inside, plus the section ripple.  Measured
    worst cases: 5.72 deg / 0.50 % (alpha = 1, one decade) and 0.63 deg / 1.7e-4
    (alpha = 1 and 0.5, two decades).  The tolerances scale with |alpha| accordingly.
    """
    f = OustaloupFilter(alpha=alpha)
    w = np.logspace(-3 + decades_in, 2 - decades_in, 300)  # the band is 1e-3..1e2 rad/s
    G = f.frequency_response(w)
    ideal = (1j * w) ** alpha
    assert np.max(np.abs(np.abs(G) / np.abs(ideal) - 1)) < abs(alpha) * mag_per_alpha
    phase_err = np.degrees(np.abs(np.angle(G) - np.angle(ideal)))
    assert np.max(phase_err) < abs(alpha) * phase_deg_per_alpha


def test_ripple_shrinks_with_order():
    """Oustaloup's approximation converges as N grows (inner band 0.1..1 rad/s)."""
    w = np.logspace(-1, 0, 200)
    errs = [
        np.max(np.abs(np.abs(OustaloupFilter(alpha=0.5, N=N).frequency_response(w)) / w**0.5 - 1))
        for N in (2, 3, 5)
    ]
    assert errs[0] > errs[1] > errs[2]


def test_state_space_matches_zpk_frequency_response():
    """The cascade realisation is the zpk product (scipy.signal.freqresp as independent path)."""
    f = OustaloupFilter(alpha=-0.2)
    w = np.logspace(-4, 3, 100)
    _, H = signal.freqresp(signal.StateSpace(*f.state_space()), w)
    # Round-off of an 11th-order lower-triangular solve; 1e-9 relative is ample.
    np.testing.assert_allclose(H, f.frequency_response(w), rtol=1e-9)


def test_poles_and_stability():
    f = OustaloupFilter(alpha=0.5)
    A, _, _, _ = f.state_space()
    # Closed form: the fastest pole is w_b (w_h/w_b)^((2N + (1 + alpha)/2)/(2N + 1)).
    fastest = 1e-3 * 1e5 ** ((10 + 0.75) / 11)
    assert -f.poles.min() == pytest.approx(fastest, rel=1e-12)
    assert -f.poles.min() == pytest.approx(77.0, abs=0.1)  # paper-reading: ~77 rad/s
    # A is lower triangular, so its eigenvalues are the poles exactly.
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(A).real), np.sort(f.poles), rtol=1e-12)
    assert np.all(f.poles < 0)
    assert abs(f.poles.min()) * 0.01 < 2.78  # RK4 at dt = 0.01 s is stable


def _rk4_amplification(z: complex) -> float:
    return abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)


def test_wide_band_breaks_rk4():
    """paper-reading: an upper corner of 1e3 rad/s puts the fastest pole near 730 rad/s."""
    wide = OustaloupFilter(alpha=0.5, band=(1e-3, 1e3))
    assert -wide.poles.min() == pytest.approx(730, rel=0.01)
    assert _rk4_amplification(wide.poles.min() * 0.01) > 1.0  # RK4 diverges at dt = 0.01
    default = OustaloupFilter(alpha=0.5)
    assert all(_rk4_amplification(p * 0.01) < 1.0 for p in default.poles)


def test_symbolic_cascade_matches_state_space():
    """cascade_step/cascade_output on CasADi symbols (as in the controller) equal A, B, C, D."""
    f = OustaloupFilter(alpha=-0.2)
    A, B, C, D = f.state_space()
    n = f.order
    xs, us, alpha, wb, wh = ca.SX.sym("x", n), ca.SX.sym("u"), *ca.SX.sym("c", 3).elements()
    zpk = oustaloup_zpk(alpha, wb, wh, f.N)
    xdot, y = cascade_step(xs.elements(), us, zpk)
    xdd, udot = ca.SX.sym("xd", n), ca.SX.sym("ud")
    ydot = cascade_output(xdd.elements(), udot, zpk)
    fun = ca.Function("f", [xs, us, xdd, udot, alpha, wb, wh], [ca.vertcat(*xdot), y, ydot])
    rng = np.random.default_rng(0)
    x, u, ud = rng.normal(size=n), 0.7, -0.3
    xd_num, y_num, ydot_num = (
        np.array(v).ravel() for v in fun(x, u, A @ x + B[:, 0] * u, ud, -0.2, 1e-3, 1e2)
    )
    # Same arithmetic in a different order: agreement to round-off (states scale ~1e2).
    np.testing.assert_allclose(xd_num, A @ x + B[:, 0] * u, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(y_num, C @ x + D[0] * u, rtol=1e-12)
    np.testing.assert_allclose(ydot_num, C @ (A @ x + B[:, 0] * u) + D[0] * ud, rtol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"alpha": float("nan")}, "alpha"),
        ({"alpha": 3.0}, "alpha"),
        ({"alpha": 0.5, "band": (1e2, 1e-3)}, "band"),
        ({"alpha": 0.5, "band": (0.0, 1e2)}, "band"),
        ({"alpha": 0.5, "band": (1e-3,)}, "band"),
        ({"alpha": 0.5, "N": 0}, "N"),
        ({"alpha": 0.5, "N": 2.5}, "N"),
    ],
)
def test_invalid_arguments(kwargs, field):
    with pytest.raises(ValueError, match=f"OustaloupFilter.{field}"):
        OustaloupFilter(**kwargs)
