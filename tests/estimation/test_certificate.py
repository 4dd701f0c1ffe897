"""The output-feedback certificate.

Truth sources: python-control's discrete H-inf norm (``control.norm``, its own bisection),
the separation principle (the loop's eigenvalues are those of the state-feedback loop and
of the estimation error, computed from the smaller matrices).
"""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.linalg

from auvcas.design.policy import design
from auvcas.estimation.certificate import discrete_hinf_norm, output_feedback_certificate
from auvcas.estimation.kalman import kalman_design
from auvcas.model.dynamics import DivingPlaneModel
from auvcas.model.vehicle import paper_vehicle
from auvcas.sim.scenarios import scenario


@pytest.fixture(scope="module")
def paper_design():
    sc = scenario("nominal", vehicle=paper_vehicle(), surge=2.0)
    return sc, design(sc.name, sc.plant), DivingPlaneModel(paper_vehicle())


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_discrete_norm_matches_python_control(seed) -> None:
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(5, 5))
    A = 0.95 * A / np.max(np.abs(np.linalg.eigvals(A)))
    B, C, D = rng.normal(size=(5, 2)), rng.normal(size=(2, 5)), 0.1 * rng.normal(size=(2, 2))
    ref = control.norm(control.ss(A, B, C, D, 0.1), p="inf", tol=1e-10)
    got, _ = discrete_hinf_norm(A, B, C, D, 0.1)
    # python-control bisects to 1e-10 relative; the sweep + golden search to ~1e-10
    assert got == pytest.approx(ref, rel=1e-8)


def _cert(sc, r, model, rate, **kw):
    kd = kalman_design("kf", model, sc.surge, rate)
    g, s = sc.guidance, r.system
    args = dict(theta_I=g.theta_I, K_z=g.K_z, B_w=s.B_w, C_z=s.C_z, D_zw=s.D_zw,
                effort_weight=r.effort_weight, alpha=r.alpha)  # fmt: skip
    args.update(kw)
    return kd, output_feedback_certificate(kd, model, r.K, **args)


@pytest.mark.slow
@pytest.mark.parametrize("cancel", [False, True])
def test_loop_eigenvalues_obey_the_separation_principle(paper_design, cancel) -> None:
    sc, r, model = paper_design
    kd, cert = _cert(sc, r, model, 10.0, cancel=cancel)
    m = kd.model
    U, h = sc.surge, m.h
    E = scipy.linalg.expm(np.block([[m.A[:4, :4], m.B[:4, None]], [np.zeros((1, 5))]]) * h)
    T4 = np.array(
        [[1, 0, 0, 0], [0, 1, 0, 0], [-1 / U, 0, 1, -sc.guidance.theta_I * sc.guidance.K_z]]
    )
    sf = np.linalg.eigvals(E[:4, :4] + np.outer(E[:4, 4], np.ravel(r.K) @ T4))
    err = np.linalg.eigvals(m.Phi @ (np.eye(6) - kd.L @ kd.C))  # prior-error dynamics
    want = np.sort_complex(np.concatenate([sf, err]))
    got = np.sort_complex(cert.eigenvalues)
    # eigenvalues of a 10x10 non-normal matrix: ~1e-8 with the double pole of the random walks
    np.testing.assert_allclose(got, want, atol=1e-6)
    assert cert.schur and cert.spectral_radius < 1
