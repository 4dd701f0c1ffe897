"""Studies: surge sweeps (plant scaling, failed designs as data, certificates checked
independently), the backend comparison (auvcas.bench.backends) and the C mission
(mission_project)."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

import auvcas
from auvcas.bench import backends as bench
from auvcas.codegen.compiler import find_compiler
from auvcas.core import _io
from auvcas.core.errors import CodegenError
from auvcas.design import surge_sweep
from auvcas.export import mission as mission_project
from auvcas.sim import plotting


@pytest.fixture(scope="module")
def sweep():
    return surge_sweep.surge_sweep([0.05, 1.0, 2.0], "perturbed")


def test_plant_entries_scale_with_surge(vehicle):
    # Truth: Eqs. 2 and 4 differentiated by hand at the origin (hydrodynamic terms ~ U,
    # stern lift ~ U^2, gravity/buoyancy independent of U); 1e-12: floating-point rounding.
    speeds = [0.3, 0.5, 1.0, 1.7, 3.0]
    sw = surge_sweep.surge_sweep(speeds, "nominal")
    U = np.array(speeds)
    mh, ip = vehicle.heave_mass, vehicle.pitch_inertia
    np.testing.assert_allclose(sw.surges, U)
    np.testing.assert_allclose(sw.A[:, 0, 0], vehicle.Z_uw * U / mh, rtol=1e-12)
    np.testing.assert_allclose(sw.A[:, 0, 1], (vehicle.mass + vehicle.Z_uq) * U / mh, rtol=1e-12)
    np.testing.assert_allclose(sw.A[:, 1, 0], vehicle.M_uw * U / ip, rtol=1e-12)
    np.testing.assert_allclose(sw.A[:, 1, 1], vehicle.M_uq * U / ip, rtol=1e-12)
    np.testing.assert_allclose(sw.A[:, 1, 2], vehicle.z_B * vehicle.buoyancy / ip, rtol=1e-12)
    np.testing.assert_allclose(sw.B[:, 0], vehicle.Z_uuds * U**2 / mh, rtol=1e-12)
    np.testing.assert_allclose(sw.B[:, 1], vehicle.M_uuds * U**2 / ip, rtol=1e-12)
    np.testing.assert_array_equal(sw.B[:, 2], 0.0)
    for row in sw.rows:  # eigenvalues of A recomputed by numpy (same matrix, sorted)
        np.testing.assert_allclose(
            np.sort_complex(row.open_loop_eigenvalues),
            np.sort_complex(np.linalg.eigvals(row.plant.A)),
            rtol=1e-12,
        )


def test_failed_design_is_a_row_not_an_exception(sweep):
    slow, fast = sweep.rows[0], sweep.rows[2]
    assert slow.surge == 0.05
    # U = 0.05: the default design (||K|| <= 20, decay 0.1 1/s) has no solution; the row
    # carries the solver's own status, named in the SynthesisError message.
    assert not slow.ok and slow.status != "optimal"
    assert slow.K is None and slow.alpha is None
    assert f"status '{slow.status}'" in slow.error
    # all open-loop poles are slower than the required decay rate: the gain must move them
    assert np.all(slow.open_loop_eigenvalues.real > -sweep.decay_rate)
    assert fast.ok and fast.status == "optimal" and fast.error is None
    np.testing.assert_array_equal(sweep.ok, [False, True, True])
    assert np.isnan(sweep.alpha[0]) and np.all(np.isnan(sweep.K[0]))
    assert "U = 0.05 m/s" in sweep.failure_report()
    with pytest.raises(ValueError, match="no gain"):
        slow.closed_loop_matrix()


def test_paper_speed_gain_matches_lmi_design(sweep, model):
    # Truth: a direct call of auvcas.design.policy.design at U = 2 (deterministic solver) ->
    # identical.
    direct = auvcas.design.policy.design("perturbed", model.linearize(surge=2.0))
    np.testing.assert_allclose(sweep.rows[2].K, direct.K.ravel(), rtol=1e-9)
    assert sweep.max_gain == 20.0 and sweep.decay_rate == 0.1  # documented scenario defaults
    assert sweep.rows[2].gain_norm <= sweep.max_gain * (1 + 1e-6)


@pytest.mark.slow
def test_certified_alpha_bounds_independent_norms(sweep):
    for row in sweep.rows[1:]:
        # The loop written out by hand: e = (w, q, theta - w/U) (Theorem 1), u = K e, and the
        # performance output z = [theta; rho u] (auvcas.design.policy default effort channel).
        U, K = row.surge, row.K.reshape(1, 3)
        T = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0 / U, 0.0, 1.0]])
        A_cl = row.plant.A + row.plant.B @ K @ T
        rho = row.result.effort_weight
        Cz = np.vstack([row.plant.C, rho * K @ T])
        Dzw = np.vstack([row.Do, np.zeros((1, row.Do.shape[1]))])
        # Truth 1: the certificate's eigenvalues are those of this loop (1e-9: rounding)
        cert_eigs = np.sort_complex(row.result.certificate.eigenvalues)
        np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A_cl)), cert_eigs, atol=1e-9)
        # Truth 2: its norm equals the certificate's (1e-8: bisection rtol) and alpha bounds it
        norm_x = auvcas.hinf_norm(A_cl, row.Di, Cz, Dzw)
        assert norm_x == pytest.approx(row.certified_hinf, rel=1e-8)
        assert norm_x <= row.alpha * (1 + 1e-6)  # the LMI's bound (certificate tolerance)
        # Truth 3: python-control frequency grid: a lower bound, close on 4000 points/7 decades
        peak = surge_sweep.frequency_peak(row.closed_loop()).peak
        assert peak <= norm_x * (1 + 1e-9)
        assert peak >= norm_x * (1 - 1e-3)
    assert "False" not in sweep.certificate_table()


def test_frequency_peak_of_resonance_closed_form():
    import control

    zeta = 0.1
    sys = control.tf([1.0], [1.0, 2 * zeta, 1.0])
    fp = surge_sweep.frequency_peak(sys)
    exact = 1 / (2 * zeta * np.sqrt(1 - zeta**2))  # resonance peak of a 2nd-order system
    w_r = np.sqrt(1 - 2 * zeta**2)
    # grid step 0.4 % in frequency: the quadratic top of the peak loses < 1e-3 relative
    assert exact * (1 - 1e-3) <= fp.peak <= exact * (1 + 1e-12)
    assert fp.omega_peak == pytest.approx(w_r, rel=5e-3)


def test_to_dict_is_strict_json(sweep):
    data = json.loads(_io.dumps(sweep.to_dict()))
    assert [r["status"] for r in data["rows"]][1:] == ["optimal", "optimal"]
    assert data["rows"][0]["K"] is None and data["rows"][0]["alpha"] is None
    np.testing.assert_allclose(data["rows"][2]["K"], sweep.rows[2].K, rtol=1e-15)


def test_sweep_bad_input():
    with pytest.raises(ValueError, match="surges"):
        surge_sweep.surge_sweep([])
    with pytest.raises(ValueError, match="surge"):
        surge_sweep.surge_sweep([1.0, -2.0])
    with pytest.raises(ValueError, match="scenario"):
        surge_sweep.surge_sweep([1.0], "bogus")
    with pytest.warns(DeprecationWarning), pytest.raises(ValueError, match="max_gain"):
        surge_sweep.surge_sweep([1.0], max_gain=0.0)  # the old keyword: still validated
    with pytest.raises(ValueError, match="omega"):
        surge_sweep.frequency_peak(None, omega=[-1.0, 1.0])


@pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
def test_compare_backends_agree():
    sc = auvcas.scenario("perturbed", gain=auvcas.core.paper.paper_gain("perturbed"))
    cmp = bench.compare_backends(sc, duration=20.0, repeats=1)
    assert set(cmp.max_abs_diff) == {"c-rk4", "c-cvodes", "rk4-cvodes"}
    assert cmp.max_abs_diff["c-rk4"] <= 1e-9  # paper-reading: same RK4 step, compiled vs VM
    assert cmp.max_depth_diff["rk4-cvodes"] <= 1e-4  # paper-reading: RK4 dt=0.01 vs CVODES 1e-10
    assert cmp.runs["c"].used == "c" and len(cmp.runs["rk4"].times_s) == 1
    # Truth: an independent simulate call reproduces the reported run (deterministic)
    ref = auvcas.simulate(sc, backend="rk4", duration=20.0)
    np.testing.assert_array_equal(cmp.results["rk4"].x, ref.x)
    assert "c-rk4" in cmp.table()
    with pytest.raises(ValueError, match="backends"):
        bench.compare_backends(sc, backends=("c", "c"))
    with pytest.raises(ValueError, match="repeats"):
        bench.compare_backends(sc, repeats=-1)


@pytest.mark.slow
@pytest.mark.skipif(
    find_compiler() is None or shutil.which("make") is None, reason="no C compiler or make"
)
def test_standalone_mission_equals_python_rk4(tmp_path):
    sc = auvcas.scenario("nominal", gain=auvcas.core.paper.paper_gain("perturbed"), duration=20.0)
    m = mission_project.build_standalone_mission(tmp_path / "c", sc)
    assert "mission.c" in m.files and (tmp_path / "c" / "mission").exists()
    # printed with %.17g; the standalone build differs from the CasADi VM by round-off only
    assert m.max_abs_diff <= 1e-12
    assert m.final_state_c[3] > 0.5  # it dived towards the 2-m command (z0 = 0)
    assert "max |difference|" in m.summary()
    with pytest.raises(CodegenError, match="Makefile"):
        mission_project.build_standalone_mission(tmp_path / "empty", sc, write=False)


def test_plots_return_figures(sweep):
    import matplotlib.pyplot as plt

    figs = [
        plotting.plot_plant_vs_surge(sweep),
        plotting.plot_design_vs_surge(sweep),
        plotting.plot_bode(sweep.closed_loops()),
    ]
    assert [len(f.axes) for f in figs[:2]] == [4, 2]
    # magnitude and phase for each of the 3 inputs omega and 2 outputs (theta, rho delta)
    assert len(figs[2].axes) == 6  # omega_i -> theta for the 3 inputs: magnitude and phase
    for ax in figs[2].axes[3:]:  # phase panels: unwrapped, no 360-degree jumps
        for line in ax.get_lines():
            y = line.get_ydata()
            assert np.max(np.abs(np.diff(y))) < 90 and -360 < np.min(y) <= np.max(y) <= 180
    with pytest.raises(ValueError, match="at least one"):
        plotting.plot_bode({})
    with pytest.raises(ValueError, match="at least one"):
        plotting.plot_depth_stern_pitch({})
    for f in figs:
        plt.close(f)


@pytest.mark.skipif(
    find_compiler() is None or shutil.which("make") is None, reason="no C toolchain"
)
def test_standalone_mission_says_when_it_is_unbounded(tmp_path):
    # a sign-flipped gain: the Python run of the same scenario (auvcas.sim.metrics.run_status)
    # leaves the envelope; the C program must say so on stderr and exit non-zero
    from auvcas.sim.closed_loop import scenario_controller
    from auvcas.sim.metrics import run_status
    from auvcas.sim.simulation import simulate

    K = -auvcas.core.paper.paper_gain("perturbed")
    sc = auvcas.scenario("nominal", gain=K, duration=30.0)
    status, why, _ = run_status(simulate(sc, scenario_controller(sc), backend="rk4"))
    assert str(status) in ("unbounded", "diverged"), why
    with pytest.raises(CodegenError, match=r"\((3)\).*(unbounded|diverged)"):
        mission_project.build_standalone_mission(tmp_path / "c", sc)


def test_ramp_comparison_uses_the_certified_output():
    # truth: the H-inf norm of z = [theta; rho delta] (rho = 1, the design's effort weight),
    # its output matrix written out here as [C; rho K T(U)]
    from auvcas.design.certificate import hinf_norm as norm
    from auvcas.design.policy import guidance_transform
    from auvcas.design.schedule import GainSchedule, closed_loop
    from auvcas.model.disturbance import DisturbanceModel
    from auvcas.model.speed import SpeedProfile
    from auvcas.studies.ramp import compare_on_ramp

    K = np.array([5.0, 2.0, 4.0])
    sched = GainSchedule(grid=[1.5, 2.5], K=[K, 1.2 * K], alpha=[1.0, 1.0], bound=1.0)
    cmp = compare_on_ramp("perturbed", speed=SpeedProfile(((0.0, 1.5), (5.0, 2.5))),
                          schedule=sched, backend="rk4", duration=5.0, frozen_points=2)  # fmt: skip
    f = cmp.frozen
    assert f.effort_weight == 1.0
    model = auvcas.DivingPlaneModel(auvcas.paper_vehicle())
    d = DisturbanceModel()
    for i, U in enumerate(f.surges):
        p = model.linearize(surge=float(U))
        Kf = cmp.fixed_gain.reshape(1, 3)
        Cz = np.vstack([p.C, Kf @ guidance_transform(3, float(U))])
        Dz = np.vstack([d.Do, np.zeros((1, d.Do.shape[1]))])
        want = norm(closed_loop(p.A, p.B, Kf, float(U)), d.Di, Cz, Dz)
        assert f.fixed_hinf[i] == pytest.approx(want, rel=1e-9)  # same norm routine
