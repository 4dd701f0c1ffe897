"""LQI depth controller: gain, guaranteed margins, feed-forward, anti-windup, a mission.

Truths: ``scipy.linalg.solve_continuous_are`` (an independent Riccati solver) for the gain;
Kalman's return-difference inequality ``|1 + L(jw)| >= 1`` of any single-input LQR loop
(Anderson and Moore, *Optimal Control*, 1990, section 5.4: peak |S| <= 1, phase margin
>= 60 deg); the hand-written Prestero equations (``tests/_prestero.py``) at the trim; the
depth row of the augmented plant against a central difference of ``z' = -U sin(theta) + w
cos(theta)``; the anti-windup formula written out.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from _prestero import prestero_rhs
from scipy.linalg import solve_continuous_are

from auvcas.control.base import ControlContext
from auvcas.control.guidance import Guidance
from auvcas.control.lqr import LQR_LAYOUT, LQRDepth
from auvcas.model.dynamics import DivingPlaneModel
from auvcas.model.presets import remus100


@pytest.fixture(scope="module")
def ctl():
    return LQRDepth.tuned(remus100(), 1.5)


def test_gain_is_the_riccati_solution(ctl):
    d = ctl.design
    P = solve_continuous_are(d.A_a, d.B_a, d.Q, d.R)
    K = np.linalg.solve(d.R, d.B_a.T @ P)
    # two Riccati solvers (SLICOT/scipy) on a 5x5 problem: agreement to ~1e-8 relative
    np.testing.assert_allclose(d.K, K, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(
        np.sort_complex(d.closed_loop), np.sort_complex(np.linalg.eigvals(d.A_a - d.B_a @ K)),
        atol=1e-8,
    )  # fmt: skip
    assert d.stable


def test_lqr_guaranteed_margins(ctl):
    from auvcas.design.margins import lqi_margins

    d = ctl.design
    m = lqi_margins(d.A_a, d.B_a, d.K)
    assert m.stable and m.loop_break.startswith("plant input")
    # Kalman: |S| <= 1 at every frequency; 1e-6 for the Hamiltonian's relative accuracy
    assert m.peak_S <= 1 + 1e-6
    assert m.phase_margin_deg >= 60 - 1e-6
    # |S| <= 1 gives |S - 1/2| <= 3/2: a balanced disk margin >= 2/3, i.e. the classical
    # LQR gain interval [1/2, 2] of the balanced disk
    assert m.disk_margin >= 2 / 3 - 1e-6


def test_depth_row_against_finite_difference(ctl):
    d = ctl.design
    w0, _, th0 = d.point
    U, h = d.surge, 1e-6

    def zdot(w, th):
        return -U * math.sin(th) + w * math.cos(th)

    # central difference of a smooth function, h = 1e-6: error ~h^2 ~ 1e-12
    assert d.A_a[3, 0] == pytest.approx((zdot(w0 + h, th0) - zdot(w0 - h, th0)) / (2 * h), abs=1e-8)
    assert d.A_a[3, 2] == pytest.approx((zdot(w0, th0 + h) - zdot(w0, th0 - h)) / (2 * h), abs=1e-8)


def _ctx(v, U):
    return ControlContext(
        model=DivingPlaneModel(v), surge=U, guidance=Guidance(), stern_limit=v.stern_limit
    )


def test_trim_feed_forward_holds_the_trim(ctl):
    v, U = remus100(), 1.5
    p = ctl.parameters(_ctx(v, U))
    w0, q0, th0 = ctl.point
    x = np.array([w0, q0, th0, 5.0])
    delta, xi_dot, _ = ctl.law()(0.0, x, [0.0], 5.0, U, p)
    assert float(delta) == pytest.approx(ctl.delta0, abs=1e-15)
    assert float(xi_dot) == 0.0
    # at the trim with that stern angle the hand-written equations are at rest (1e-12:
    # round-off of ~300 N forces over ~66 kg, as in tests/model/test_trim.py)
    assert np.abs(prestero_rhs(v, U, x, float(delta))).max() <= 1e-12


def test_anti_windup_back_calculation(ctl):
    v, U = remus100(), 1.5
    p = ctl.parameters(_ctx(v, U))
    c = LQR_LAYOUT.unpack(p)
    K = np.asarray(ctl.K)
    w0, q0, th0 = ctl.point
    x = np.array([w0, q0, th0, 0.0])
    z_ref, xi = 10.0, 50.0  # 10 m too shallow: e_z = -10 m, clamped to -2 m
    s = np.array([0.0, 0.0, 0.0, -ctl.depth_error_limit, xi])
    u = ctl.delta0 - K @ s
    sat = float(np.clip(u, -v.stern_limit, v.stern_limit))
    assert abs(u) > v.stern_limit  # the case tested is saturated
    delta, xi_dot, _ = ctl.law()(0.0, x, [xi], z_ref, U, p)
    assert float(delta) == pytest.approx(sat, abs=1e-15)
    expected = -ctl.depth_error_limit - (sat - u) / (K[4] * ctl.tracking_time)
    assert float(xi_dot) == pytest.approx(expected, rel=1e-12)
    assert float(c.aw) == pytest.approx(1 / (K[4] * ctl.tracking_time), rel=1e-15)


@pytest.mark.slow
def test_mission_reaches_each_depth(ctl):
    # truth: the commanded depths themselves; the integral removes the steady error that the
    # net buoyancy would leave (1 cm after 100 s at rest on each step)
    import auvcas

    sc = auvcas.scenario("nominal", vehicle=remus100(), surge=1.5)
    res = auvcas.simulate(sc, controller=ctl, backend="rk4")
    for t_end, z in ((195.0, 2.0), (395.0, 8.0), (595.0, 6.0)):
        i = int(np.searchsorted(res.t, t_end))
        assert res.x[i, 3] == pytest.approx(z, abs=0.01)
    assert np.abs(res.delta).max() <= remus100().stern_limit + 1e-12
