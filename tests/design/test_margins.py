"""Loop margins at the plant input against closed forms and an independent frequency sweep.

Truths:
* ``L = k / (s (s + a))`` (integrator plus first-order lag): no phase crossover (GM = inf);
  gain crossover ``w_c^2 = (sqrt(a^4 + 4 k^2) - a^2) / 2``, PM = ``90 - atan(w_c / a)`` deg;
  ``S - T = (s^2 + a s - k) / (s^2 + a s + k)`` has ``|S - T|^2 = 1 + 4 k w^2 / ((k - w^2)^2 +
  a^2 w^2)``, largest at ``w^2 = k``: ``||S - T|| = sqrt(1 + 4 k / a^2)``, so the balanced disk
  margin is ``2 / sqrt(1 + 4 k / a^2)`` (all by hand).
* ``L = k / (s (s + a) (s + b))``: phase crossover at ``w^2 = a b``, GM = ``a b (a + b) / k``.
* A real design: every figure recomputed from ``L(jw)`` on a dense frequency grid in numpy
  (no python-control, no Hamiltonian), and the disk margin against ``control.disk_margins``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvcas.design import policy
from auvcas.design.margins import LOOP_BREAK, loop_margins
from auvcas.model.dynamics import DivingPlaneModel
from auvcas.model.vehicle import paper_vehicle


def _int_lag(a, k):
    return np.array([[0.0, 1.0], [0.0, -a]]), np.array([[0.0], [1.0]]), np.array([[-k, 0.0]])


@pytest.mark.parametrize(("a", "k"), [(1.0, 1.0), (0.5, 2.0), (3.0, 0.2)])
def test_integrator_lag_closed_form(a, k):
    m = loop_margins(*_int_lag(a, k))
    wc = math.sqrt((math.sqrt(a**4 + 4 * k**2) - a**2) / 2)
    # closed forms vs python-control's crossing search and the Hamiltonian norm: both are
    # iterative to ~1e-10 relative; 1e-7 leaves room and would catch any formula slip
    assert math.isinf(m.gain_margin) and math.isnan(m.phase_crossover)
    assert m.gain_crossover == pytest.approx(wc, rel=1e-7)
    assert m.phase_margin_deg == pytest.approx(90 - math.degrees(math.atan(wc / a)), rel=1e-7)
    alpha = 2 / math.sqrt(1 + 4 * k / a**2)
    assert m.disk_margin == pytest.approx(alpha, rel=1e-7)
    assert m.disk_phase_margin_deg == pytest.approx(math.degrees(2 * math.atan(alpha / 2)))
    assert m.disk_gain_margin[0] == pytest.approx((2 - alpha) / (2 + alpha))
    assert m.loop_break == LOOP_BREAK


def test_gain_margin_closed_form():
    a, b, k = 1.0, 2.0, 1.0
    A = np.array([[0.0, 1.0, 0.0], [0.0, -a, 1.0], [0.0, 0.0, -b]])
    m = loop_margins(A, np.array([[0.0], [0.0], [1.0]]), np.array([[-k, 0.0, 0.0]]))
    assert m.gain_margin == pytest.approx(a * b * (a + b) / k, rel=1e-7)
    assert m.gain_margin_db == pytest.approx(20 * math.log10(6.0), rel=1e-7)
    assert m.phase_crossover == pytest.approx(math.sqrt(a * b), rel=1e-7)


def _sweep(A, B, Kx, w):
    """L(jw) on a grid, written out in numpy."""
    M = 1j * w[:, None, None] * np.eye(A.shape[0]) - A  # (N, n, n)
    X = np.linalg.solve(M, np.broadcast_to(B, (len(w), *B.shape)))
    return -(Kx @ X)[:, 0, 0]


@pytest.mark.slow
def test_design_margins_against_a_frequency_sweep():
    plant = DivingPlaneModel(paper_vehicle()).linearize(surge=2.0)
    res = policy.design("nominal", plant)
    Kx = res.K @ res.T
    m = loop_margins(plant.A, plant.B, Kx, loop="A + B K T")
    w = np.logspace(-3, 3, 60001)
    L = _sweep(plant.A, plant.B, Kx, w)
    S = 1 / (1 + L)
    # a grid of 10 000 points per decade resolves a peak to ~(dw/w)^2 ~ 1e-7 relative; the
    # peaks of these well-damped loops are smooth, so 1e-5 is safe and still tight
    assert m.peak_S == pytest.approx(np.abs(S).max(), rel=1e-5)
    assert m.peak_T == pytest.approx(np.abs(1 - S).max(), rel=1e-5)
    assert m.disk_margin == pytest.approx(1 / np.abs(S - 0.5).max(), rel=1e-5)
    mag = np.abs(L)
    cross = np.flatnonzero(np.diff(np.sign(mag - 1)))
    if len(cross):
        i = cross[0]
        pm = 180 + math.degrees(np.angle(L[i]))
        assert m.phase_margin_deg == pytest.approx(pm, abs=0.05)  # grid step ~0.03 deg here
    import control

    dm = control.disk_margins(control.ss(plant.A, plant.B, -Kx, 0), w[::10])[0]
    assert m.disk_margin == pytest.approx(float(dm), rel=1e-4)  # its own grid, 1000 / decade
    assert "plant input" in m.summary() and "A + B K T" in m.summary()


def test_unstable_loop_says_so():
    # L = k/(s(s+a)) with k < 0: A + B K has a pole at the right of the axis (by hand: the
    # characteristic polynomial s^2 + a s + k has a positive root for k < 0)
    m = loop_margins(*_int_lag(1.0, -1.0))
    assert not m.stable and "unstable" in m.summary()
    assert loop_margins(*_int_lag(1.0, 1.0)).stable
