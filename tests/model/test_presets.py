"""REMUS 100 preset, its model and Jacobians, and an open-loop run against an independent ODE.

Truth sources: Prestero (2001) ch. 4 tables (the preset's numbers, retyped here); the
Prestero/Fossen longitudinal equations written out below in plain numpy (not via the
model); central finite differences; scipy's DOP853 at rtol 1e-12.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from _prestero import prestero_rhs
from scipy.integrate import solve_ivp

import auvcas
from auvcas.cli import main
from auvcas.control.open_loop import OpenLoop
from auvcas.model.dynamics import DivingPlaneModel
from auvcas.model.presets import PRESETS, preset_summary, remus100
from auvcas.model.trim import trim
from auvcas.model.vehicle_file import get_vehicle

# Prestero (2001) ch. 4, retyped from the thesis tables (not from auvcas.model.presets)
PRESTERO = {
    "weight": 299.0,
    "buoyancy": 306.0,
    "inertia_y": 3.45,
    "z_G": 0.0196,
    "Z_wdot": -35.5,
    "Z_qdot": -1.93,
    "M_wdot": -1.93,
    "M_qdot": -4.88,
    "Z_uw": -28.6,
    "Z_uq": -5.22,
    "M_uw": 24.0,
    "M_uq": -2.0,
    "Z_ww": -131.0,
    "Z_qq": -0.632,
    "M_ww": 3.18,
    "M_qq": -188.0,
    "Z_uuds": -9.64,
    "M_uuds": -6.15,
}


def test_remus_preset_is_prestero():
    v = remus100()
    for name, value in PRESTERO.items():
        assert getattr(v, name) == value, name
    assert v.mass == pytest.approx(299.0 / 9.81, rel=1e-15)  # m = W / g
    assert v.x_G == v.x_B == v.z_B == 0.0  # origin at the centre of buoyancy
    assert math.degrees(v.stern_limit) == pytest.approx(13.6, rel=1e-14)
    assert v.speed_range == (0.5, 2.5) and v.nominal_speed == 1.5


def test_registry_and_get_vehicle():
    assert set(PRESETS) == {"paper", "remus100"}
    assert get_vehicle("remus100") == remus100()
    assert get_vehicle("paper") == auvcas.paper_vehicle()
    with pytest.raises(ValueError, match="unknown vehicle 'remus'; presets: paper, remus100"):
        get_vehicle("remus")
    with pytest.raises(ValueError, match="not found"):
        get_vehicle("/nonexistent/v.toml")


@pytest.mark.parametrize("U", [0.5, 1.0, 1.5, 2.5])
@pytest.mark.parametrize("x", [(0.1, -0.05, 0.2, 0.0), (-0.3, 0.2, -0.4, 5.0)])
def test_model_equals_hand_written_equations(U, x):
    # independent truth: the equations written out above (no auvcas.model.dynamics code)
    v = remus100()
    model = DivingPlaneModel(v)
    got = np.asarray(model.dynamics(x, 0.07, U)).ravel()
    want = prestero_rhs(v, U, np.array(x), 0.07)
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-15)  # round-off only


def _points(U: float) -> list[tuple[float, float, float]]:
    tr = trim(remus100(), U)
    return [(0.0, 0.0, 0.0), (0.05, 0.02, 0.1), (-0.1, -0.05, -0.2), tr.point]


# 1.0 m/s has no level trim within the stern limit (test_trim.py): 2.0 m/s instead
@pytest.mark.parametrize("U", [0.5, 1.5, 2.0, 2.5])
def test_jacobians_against_central_differences(U):
    v = remus100()
    model = DivingPlaneModel(v)
    h = 1e-7

    def f(x3, d):
        return np.asarray(model.dynamics(np.append(x3, 0.0), d, U)).ravel()[:3]

    Minv = np.abs(np.linalg.inv(v.mass_matrix))
    # At w = 0 or q = 0 the central difference of w|w| (q|q|) is h, not the exact 0: bound
    # that by h * |Minv| (|Z_ww| + |Z_qq|, |M_ww| + |M_qq|); elsewhere the truncation error
    # is O(h^2) and round-off ~eps |f| / h ~ 1e-9.
    kink = h * Minv @ np.array([abs(v.Z_ww) + abs(v.Z_qq), abs(v.M_ww) + abs(v.M_qq)])
    atol = np.append(kink, 0.0)[:, None] + 1e-8
    for p in _points(U):
        p = np.array(p)
        delta = 0.03
        A, B = (np.asarray(M) for M in model.jacobians(p, delta, U))
        A_fd = np.column_stack(
            [(f(p + h * e, delta) - f(p - h * e, delta)) / (2 * h) for e in np.eye(3)]
        )
        B_fd = ((f(p, delta + h) - f(p, delta - h)) / (2 * h)).reshape(3, 1)
        assert np.all(np.abs(A - A_fd) <= atol), (U, p, A - A_fd)
        assert np.all(np.abs(B - B_fd) <= 1e-8), (U, p, B - B_fd)  # affine in delta
        # linearize() at delta = 0 gives the same A, B (affine in delta)
        plant = model.linearize(surge=U, point=p)
        np.testing.assert_allclose(plant.A, A, rtol=0, atol=1e-14)
        np.testing.assert_allclose(plant.B, B, rtol=0, atol=1e-14)


def _reference(v, U, x0, knots, t_end, t_eval):
    """DOP853 through each constant-delta piece, restarted at the knots (exact switches)."""
    times = [k[0] for k in knots] + [math.inf]
    x, out_t, out_x = np.array(x0, dtype=float), [], []
    edges = [0.0] + [t for t in times[1:-1] if 0 < t < t_end] + [t_end]
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        d = [k[1] for k in knots if k[0] <= a + 1e-12][-1]
        d = float(np.clip(d, -v.stern_limit, v.stern_limit))
        te = t_eval[(t_eval >= a) & (t_eval < b)]
        sol = solve_ivp(
            lambda t, y, d=d: prestero_rhs(v, U, y, d), (a, b), x, method="DOP853",
            rtol=1e-12, atol=1e-13, t_eval=np.append(te, b),
        )  # fmt: skip
        out_t.append(sol.t[:-1])
        out_x.append(sol.y[:, :-1].T)
        x = sol.y[:, -1]
    out_t.append([t_end])
    out_x.append(x[None, :])
    return np.concatenate(out_t), np.vstack(out_x)


def _scenario(v, U, x0):
    return auvcas.scenario("nominal", vehicle=v, surge=U, gain=(0.0, 0.0, 0.0), x0=x0)


@pytest.mark.slow
def test_open_loop_constant_stern_matches_independent_integration():
    # from a perturbed trim, a constant stern angle for 10 s; RK4 at dt = 0.01 has global
    # error ~C dt^4 ~ 1e-9 here (open-loop growth e^{0.4 t} included): 1e-7 is the bound
    v, U = remus100(), 1.5
    tr = trim(v, U)
    x0 = (tr.w + 0.02, 0.01, tr.theta + 0.05, 0.0)
    knots = ((0.0, tr.delta + 0.03),)
    res = auvcas.simulate(
        _scenario(v, U, x0), controller=OpenLoop(knots), backend="rk4", dt=0.01, duration=10.0
    )
    t, X = _reference(v, U, x0, knots, 10.0, res.t)
    np.testing.assert_allclose(t, res.t, atol=1e-12)
    np.testing.assert_allclose(res.x, X, rtol=0, atol=1e-7)
    assert np.all(res.delta == tr.delta + 0.03)


@pytest.mark.slow
def test_open_loop_steps_match_independent_integration():
    # Stern steps on grid points: the RK4 step ending on a knot evaluates its last stage
    # with the new angle, an error ~ dt/6 |G| |d delta| per switch (G = input column,
    # ~0.3 m/s^2 and 1.6 rad/s^2 per rad at 1.5 m/s), then grown by the open-loop
    # instability (e^{0.4 t}): a first-order error.  So (1) the error is below that bound
    # and (2) halving dt halves it (ratio 2 +/- 10 %); a wrong knot time or angle would
    # leave an O(1) error that does not converge.
    v, U = remus100(), 1.5
    tr = trim(v, U)
    x0 = tr.x0
    knots = ((0.0, tr.delta), (1.0, tr.delta + 0.05), (3.0, tr.delta - 0.05), (5.0, tr.delta))
    T = 8.0
    G = np.abs(np.asarray(DivingPlaneModel(v).input_matrix(U)).ravel())
    jumps = np.abs(np.diff([k[1] for k in knots])).sum()
    errs = []
    for dt in (0.01, 0.005):
        res = auvcas.simulate(
            _scenario(v, U, x0), controller=OpenLoop(knots), backend="rk4", dt=dt, duration=T
        )
        _, X = _reference(v, U, x0, knots, T, res.t)
        err = np.abs(res.x - X).max()
        bound = dt / 6 * G.max() * jumps * math.exp(0.4 * T) * max(1.0, U)
        assert err <= bound, (dt, err, bound)
        errs.append(err)
    assert errs[0] / errs[1] == pytest.approx(2.0, rel=0.1)
    # the response is not trivial: the stern steps moved the vehicle off trim depth
    assert np.abs(X[:, 3]).max() > 0.05


def test_open_loop_holds_trim_depth():
    # at the trim state with the trim stern angle, every derivative is ~1e-16: depth stays
    v, U = remus100(), 2.5
    tr = trim(v, U)
    res = auvcas.simulate(
        _scenario(v, U, tr.x0), controller=OpenLoop(((0.0, tr.delta),)), backend="rk4",
        dt=0.05, duration=20.0,
    )  # fmt: skip
    assert np.abs(res.x[:, 3]).max() < 1e-9
    np.testing.assert_allclose(res.x[-1, :3], tr.point, atol=1e-9)


def test_preset_summary_remus():
    s = preset_summary(remus100())
    assert s["net_weight"] == -7.0  # W - B, Prestero
    assert s["stern_limit_deg"] == pytest.approx(13.6)
    eig = np.array([complex(*p) for p in s["eigenvalues_origin"]])
    A = DivingPlaneModel(remus100()).linearize(surge=1.5).A
    # same eigenvalues as numpy on the Jacobian, and the characteristic polynomial's
    # coefficients (trace, determinant) agree
    assert np.sum(eig).real == pytest.approx(np.trace(A), rel=1e-12)
    assert np.prod(eig).real == pytest.approx(np.linalg.det(A), rel=1e-10)
    # REMUS is open-loop unstable in pitch at 1.5 m/s (Munk moment M_uw > 0)
    assert max(eig.real) > 0
    assert s["trim"]["residual"] <= 1e-10


def test_cli_vehicles_json(capsys):
    assert main(["vehicles", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["presets"]) == {"paper", "remus100"}
    assert out["presets"]["remus100"]["mass"] == pytest.approx(299 / 9.81)


def test_cli_vehicles_text_and_template(capsys):
    assert main(["vehicles"]) == 0
    text = capsys.readouterr().out
    assert "remus100" in text and "13.6 deg" in text
    assert main(["vehicles", "--template"]) == 0
    from auvcas.model.vehicle_file import loads_vehicle

    assert loads_vehicle(capsys.readouterr().out) == remus100()


def test_vehicle_argument(tmp_path, capsys):
    import argparse

    from auvcas.cli._common import ArgumentParser
    from auvcas.cli._vehicle_arg import add_vehicle_argument, vehicle_from_args

    p = ArgumentParser(prog="x")
    add_vehicle_argument(p)
    assert vehicle_from_args(p.parse_args([])) == auvcas.paper_vehicle()
    assert vehicle_from_args(p.parse_args(["--vehicle", "remus100"])) == remus100()
    f = tmp_path / "v.toml"
    f.write_text('[vehicle]\nbase = "remus100"\nweight = 306.0\n')
    assert vehicle_from_args(p.parse_args(["--vehicle", str(f)])).weight == 306.0
    f.write_text('[vehicle]\nbase = "remus100"\nweight = -1\n')
    with pytest.raises(SystemExit) as exc:
        p.parse_args(["--vehicle", str(f)])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "vehicle.weight" in err and str(f) in err
    assert isinstance(p, argparse.ArgumentParser)
