"""The audit of the paper's printed LMI results finds the paper-reading problems.

Truth: paper-reading (alpha = -0.5454, X eigenvalue -0.023, A + BK eigenvalue +4.88,
A - BK stable; Cases 2-3 consistent) and numpy recomputation from paper_values.json here.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from auvcas import audit_paper_results
from auvcas.core import _io


@pytest.fixture(scope="module")
def audit():
    return audit_paper_results()


def test_case1_problems_found(audit, paper_values):
    c1 = audit.cases["nominal"]
    assert c1.alpha == -0.5454 and not c1.alpha_positive
    assert not c1.X_positive_definite
    # paper-reading: X has an eigenvalue -0.023 (printed X has 4 decimals -> 1e-3 tolerance).
    assert c1.X_eigenvalues[0] == pytest.approx(-0.023, abs=1e-3)
    assert not c1.A_plus_BK_hurwitz and c1.A_minus_BK_hurwitz
    # paper-reading: A + BK has eigenvalue +4.88 (2 decimals quoted).
    assert np.max(c1.eig_A_plus_BK.real) == pytest.approx(4.88, abs=5e-3)
    text = "\n".join(audit.findings)
    assert "Case 1 (nominal): printed alpha = -0.5454 violates alpha > 0" in text
    assert "not positive definite" in text and "-0.0234" in text
    assert "A + B K is unstable" in text and "4.881" in text
    # Both readings of the printed "X" in Eq. 18 fail (an indefinite X cannot be P > 0,
    # and its inverse is indefinite too).
    names = {ch.name: ch for ch in c1.lmi_checks}
    assert not names["Eq. 18 with P = X"].satisfied
    assert not names["Eq. 18 with P = X^-1"].satisfied


def test_cases_2_and_3_consistent(audit, paper_values):
    A = np.array(paper_values["linear_model_u2"]["A"])
    B = np.array(paper_values["linear_model_u2"]["B"])
    for case in ("perturbed", "uncertain"):
        a = audit.cases[case]
        printed = paper_values["lmi_results"][case]
        assert a.alpha_positive and a.X_positive_definite
        assert a.K_consistent and a.K_rel_error < 1e-3  # printed to 4-5 significant digits
        K = np.array(printed["K"]).reshape(1, 3)
        np.testing.assert_allclose(a.eig_A_plus_BK, np.linalg.eigvals(A + B @ K))
        assert a.A_plus_BK_hurwitz
        # Independent recomputation of K = W X^-1 from the JSON.
        K_wx = np.array(printed["W"]) @ np.linalg.inv(np.array(printed["X"]))
        np.testing.assert_allclose(a.K_from_W_X, K_wx, rtol=1e-10)


def test_case3_both_last_block_variants_reported(audit):
    names = [ch.name for ch in audit.cases["uncertain"].lmi_checks]
    assert any("-beta I" in n for n in names) and any("-alpha I" in n for n in names)
    assert any("Eq. 24 vs Algorithm 3" in f for f in audit.findings)
    assert any("prints no g1, g2, eps, W_u" in f for f in audit.findings)


def test_to_dict_is_strict_json(audit):
    data = json.loads(_io.dumps(audit.to_dict()))
    assert set(data["cases"]) == {"nominal", "perturbed", "uncertain"}
    assert data["findings"] == audit.findings
