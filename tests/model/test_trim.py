"""Trim of REMUS 100: residuals, path constraint, stern-limit failure, the trim's plant.

Truth: the residual is re-evaluated with the hand-written Prestero equations of
``test_vehicles.prestero_rhs`` (independent of the model graph the solver used).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from _prestero import prestero_rhs

from auvcas.model.presets import remus100
from auvcas.model.trim import Trim, TrimError, trim


@pytest.mark.parametrize("U", [0.5, 1.5, 2.0, 2.5])
def test_level_trim_residual(U):
    v = remus100()
    tr = trim(v, U)
    assert isinstance(tr, Trim) and tr.q == 0.0 and tr.gamma == 0.0
    assert tr.residual <= 1e-10
    xdot = prestero_rhs(v, U, np.array(tr.x0), tr.delta)
    # independent re-check: w' = q' = 0 and level flight z' = 0 (round-off of ~300 N forces
    # divided by ~66 kg: 1e-12 is far above it and far below any real error)
    assert np.abs(xdot).max() <= 1e-12
    assert abs(tr.delta) <= v.stern_limit
    # positively buoyant (B > W): nose down, heave up, stern angle negative
    assert tr.theta < 0 and tr.w < 0 and tr.delta < 0


def test_trim_needs_more_stern_at_lower_speed_above_1_2_m_s():
    # fin force ~ U^2: between 1.3 and 2.5 m/s the needed |delta| falls with speed
    deltas = [abs(trim(remus100(), U).delta) for U in (1.3, 1.5, 2.0, 2.5)]
    assert deltas == sorted(deltas, reverse=True)


def test_no_trim_within_stern_limit_names_the_speed():
    # at 1.0 m/s the 7 N of net buoyancy needs about -17 deg of stern plane (> 13.6 deg)
    with pytest.raises(TrimError, match=r"U = 1 m/s.*stern limit|stern limit.*U = 1 m/s"):
        trim(remus100(), 1.0)


def test_flight_path_and_pitch_targets():
    v, U = remus100(), 1.5
    g = math.radians(5.0)
    tr = trim(v, U, gamma=g)
    assert tr.residual <= 1e-10
    xdot = prestero_rhs(v, U, np.array(tr.x0), tr.delta)
    assert xdot[3] == pytest.approx(-math.hypot(U, tr.w) * math.sin(g), abs=1e-12)
    tp = trim(v, U, theta=0.0)
    assert tp.theta == 0.0 and tp.residual <= 1e-10
    xdot = prestero_rhs(v, U, np.array(tp.x0), tp.delta)
    assert np.abs(xdot[:2]).max() <= 1e-12
    # at zero pitch the buoyant vehicle climbs: z' = w < 0, so gamma > 0
    assert tp.gamma > 0
    with pytest.raises(ValueError, match="not both"):
        trim(v, U, gamma=0.1, theta=0.0)
    with pytest.raises(ValueError, match="surge"):
        trim(v, float("nan"))


def test_trim_plant_is_jacobian_about_trim():
    v, U = remus100(), 1.5
    tr = trim(v, U)
    plant = tr.plant()
    assert plant.point == tr.point
    # A13 = d w'/d theta at the trim includes -(W - B) sin(theta) / (m - Z_wdot)-type terms:
    # check A against a central difference of the hand-written equations (h = 1e-6;
    # q = 0 is a kink of q|q|, error <= h |Minv| |M_qq| ~ 3e-5)
    h = 1e-6
    x = np.array(tr.x0)
    cols = []
    for i in range(3):
        e = np.zeros(4)
        e[i] = h
        cols.append(
            (prestero_rhs(v, U, x + e, tr.delta) - prestero_rhs(v, U, x - e, tr.delta))[:3]
            / (2 * h)
        )
    np.testing.assert_allclose(plant.A, np.column_stack(cols), atol=3e-5)
