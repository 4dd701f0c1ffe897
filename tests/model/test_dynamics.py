"""Model and linearisation (paper-reading): truth sources are the paper's printed A, B,
central finite differences of the model's own dynamics, and the Jacobian of Eqs. 2-5
derived by hand below."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import auvcas

SPEEDS = (0.5, 1.0, 2.0, 3.3)
POINTS = ((0.0, 0.0, 0.0), (0.1, 0.1, 0.1), (-0.3, 0.2, -0.6), (0.05, -0.4, 1.2))


def hand_jacobian(v: auvcas.Vehicle, U: float, point) -> tuple[np.ndarray, np.ndarray]:
    """d/d(w, q, theta) and d/d(delta) of Eqs. 2, 4, 5, differentiated by hand."""
    _, _, th = point
    mh, ip = v.mass - v.Z_wdot, v.inertia_y - v.M_qdot
    A = np.array(
        [
            [
                v.Z_uw * U / mh,
                (v.mass + v.Z_uq) * U / mh,
                -(v.weight - v.buoyancy) * np.sin(th) / mh,
            ],
            [v.M_uw * U / ip, v.M_uq * U / ip, v.z_B * v.buoyancy * np.cos(th) / ip],
            [0.0, 1.0, 0.0],
        ]
    )
    B = np.array([[v.Z_uuds * U**2 / mh], [v.M_uuds * U**2 / ip], [0.0]])
    return A, B


def test_paper_method_reproduces_printed_matrices(model, paper_values):
    lin = paper_values["linear_model_u2"]
    plant = model.linearize(surge=2.0, method="paper")
    # Printed to 4 decimals: agreement within half a unit of the last printed digit.
    tol = 0.5 * 10.0 ** -lin["printed_decimals"]
    np.testing.assert_allclose(plant.A, lin["A"], rtol=0, atol=tol)
    np.testing.assert_allclose(plant.B, lin["B"], rtol=0, atol=tol)
    np.testing.assert_array_equal(plant.C, lin["C"])


@pytest.mark.parametrize("U", SPEEDS)
@pytest.mark.parametrize("point", POINTS)
def test_jacobian_matches_central_differences(model, U, point):
    plant = model.linearize(surge=U, point=point)
    h = 1e-6
    x0 = np.array([*point, 0.0])
    f = lambda x, d: np.array(model.dynamics(x, d, U)).ravel()[:3]  # noqa: E731
    A_fd = np.column_stack(
        [(f(x0 + h * e, 0.0) - f(x0 - h * e, 0.0)) / (2 * h) for e in np.eye(4)[:3]]
    )
    B_fd = ((f(x0, h) - f(x0, -h)) / (2 * h)).reshape(3, 1)
    # Central differences have O(h^2 f''') truncation (~1e-12 here) plus rounding
    # eps*|f|/h ~ 1e-10; 1e-8 leaves margin for both.
    np.testing.assert_allclose(plant.A, A_fd, rtol=0, atol=1e-8)
    np.testing.assert_allclose(plant.B, B_fd, rtol=0, atol=1e-8)


@pytest.mark.parametrize("U", SPEEDS)
@pytest.mark.parametrize("point", POINTS)
def test_jacobian_matches_hand_derivation(vehicle, model, U, point):
    plant = model.linearize(surge=U, point=point)
    A, B = hand_jacobian(vehicle, U, point)
    # Same closed form evaluated two ways: equal to rounding (a few ulps of entries ~ 10).
    np.testing.assert_allclose(plant.A, A, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(plant.B, B, rtol=1e-13, atol=1e-14)


def test_jacobian_on_a_non_normalised_vehicle(vehicle):
    # Effective mass/inertia != 1 exercise the divisions of Eqs. 2 and 4.
    v = dataclasses.replace(vehicle, mass=30.0, Z_wdot=-12.0, inertia_y=4.0, M_qdot=-1.5)
    model = auvcas.DivingPlaneModel(v)
    plant = model.linearize(surge=1.7, point=(0.1, -0.2, 0.3))
    A, B = hand_jacobian(v, 1.7, (0.1, -0.2, 0.3))
    np.testing.assert_allclose(plant.A, A, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(plant.B, B, rtol=1e-13, atol=1e-14)


@pytest.mark.parametrize("method", ["jacobian", "paper"])
def test_hydrodynamic_entries_scale_with_U_and_B_with_U_squared(model, method):
    p1 = model.linearize(surge=1.0, method=method)
    s = 2.7
    p2 = model.linearize(surge=s, method=method)
    hydro = [(0, 0), (0, 1), (1, 0), (1, 1)]  # U-proportional entries of Eq. 12
    for i, j in hydro:
        assert p2.A[i, j] == pytest.approx(s * p1.A[i, j], rel=1e-13)
    for i, j in [(0, 2), (1, 2), (2, 0), (2, 1), (2, 2)]:  # U-independent entries
        assert p2.A[i, j] == pytest.approx(p1.A[i, j], rel=1e-13, abs=1e-15)
    np.testing.assert_allclose(p2.B, s**2 * p1.B, rtol=1e-13)


@pytest.mark.parametrize("U", SPEEDS)
def test_methods_differ_only_in_A13_at_theta0_zero(vehicle, model, U):
    jac = model.linearize(surge=U, point=(0.2, -0.1, 0.0), method="jacobian")
    pap = model.linearize(surge=U, point=(0.2, -0.1, 0.0), method="paper")
    diff = np.abs(jac.A - pap.A)
    mask = np.ones((3, 3), bool)
    mask[0, 2] = False
    assert np.all(diff[mask] <= 1e-14)
    np.testing.assert_allclose(jac.B, pap.B, rtol=1e-14)
    # Closed forms: Jacobian A13 = -(W-B) sin(0) = 0; paper A13 = (W-B)/(m-Z_wdot).
    assert jac.A[0, 2] == 0.0
    assert pap.A[0, 2] == pytest.approx((vehicle.weight - vehicle.buoyancy) / vehicle.heave_mass)


def test_dynamics_function_is_named_and_depth_kinematics(model):
    assert model.dynamics.name() == "dynamics"
    assert model.dynamics.name_in() == ["x", "delta", "U"]
    # Eq. 3 closed form: z' = -U sin(theta) + w cos(theta).
    x = np.array([0.3, 0.0, 0.2, 5.0])
    zdot = float(model.dynamics(x, 0.0, 1.5)[3])
    assert zdot == pytest.approx(-1.5 * np.sin(0.2) + 0.3 * np.cos(0.2), rel=1e-15)


def test_drift_plus_input_reconstructs_dynamics(model):
    x3 = np.array([0.1, -0.2, 0.4])
    full = np.array(model.dynamics(np.r_[x3, 0.0], 0.17, 2.2)).ravel()[:3]
    split = (
        np.array(model.drift(x3, 2.2)).ravel() + 0.17 * np.array(model.input_matrix(2.2)).ravel()
    )
    np.testing.assert_allclose(full, split, rtol=1e-14, atol=1e-15)


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        ({"surge": 0.0}, "surge must be > 0"),
        ({"surge": -2.0}, "surge must be > 0"),
        ({"surge": float("nan")}, "surge must be finite"),
        ({"surge": float("inf")}, "surge must be finite"),
        ({"surge": 2.0, "point": (0.0, 0.0)}, "point must have 3 entries"),
        ({"surge": 2.0, "point": (0.0, float("nan"), 0.0)}, "point must be finite"),
        ({"surge": 2.0, "method": "euler"}, "method must be 'jacobian' or 'paper'"),
    ],
)
def test_bad_linearize_input_raises_value_error(model, kwargs, fragment):
    with pytest.raises(ValueError, match=fragment):
        model.linearize(**kwargs)


def test_to_statespace_matches_plant_dc_gain(model):
    control = pytest.importorskip("control")
    plant = model.linearize(surge=2.0)
    sys = plant.to_statespace()
    assert isinstance(sys, control.StateSpace)
    # Independent truth: DC gain -C A^-1 B.
    dc = -(plant.C @ np.linalg.solve(plant.A, plant.B)).item()
    assert float(np.real(control.dcgain(sys))) == pytest.approx(dc, rel=1e-12)
