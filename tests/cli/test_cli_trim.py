"""`auvcas trim`: the trim per speed against independent root-finders.

Truth: ``scipy.optimize.fsolve`` on (i) the hand-written Prestero equations of
``tests/_prestero.py`` and (ii) the model's CasADi ``dynamics`` Function, both solved for
level flight (``w = U tan(theta)``, so ``z' = 0``) from a start other than the origin that
auvcas's Newton iteration uses.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from _cli import run_cli
from _prestero import prestero_rhs
from scipy.optimize import fsolve

from auvcas.model.dynamics import model_family
from auvcas.model.presets import remus100
from auvcas.model.vehicle import vehicle_coefficients


def _fsolve_prestero(v, U):
    def f(y):
        th, d = y
        return prestero_rhs(v, U, np.array([U * math.tan(th), 0.0, th, 0.0]), d)[:2]

    y, _, ier, msg = fsolve(f, [-0.05, -0.1], xtol=1e-13, full_output=True)
    assert ier == 1, msg
    return y


def _fsolve_casadi(v, U):
    fam, c = model_family(), vehicle_coefficients(v)

    def f(y):
        th, d = y
        x = [U * math.tan(th), 0.0, th, 0.0]
        return np.asarray(fam.dynamics(x, d, U, c), dtype=float).ravel()[:2]

    y, _, ier, msg = fsolve(f, [-0.05, -0.1], xtol=1e-13, full_output=True)
    assert ier == 1, msg
    return y


def test_trim_json_matches_independent_root_finders(capsys):
    v = remus100()
    rc, out, err = run_cli(["trim", "--vehicle", "remus100", "--surge", "1,1.5,2.5", "--json"],
                           capsys)  # fmt: skip
    assert rc == 0, err
    data = json.loads(out)
    assert data["vehicle"] == "remus100"
    assert data["stern_limit_deg"] == pytest.approx(13.6, abs=1e-12)
    rows = {r["surge"]: r for r in data["trims"]}
    for U in (1.0, 1.5, 2.5):
        r = rows[U]
        for th, d in (_fsolve_prestero(v, U), _fsolve_casadi(v, U)):
            # fsolve at xtol 1e-13 on a well-conditioned 2x2 problem: 1e-9 rad is far
            # above both solvers' round-off and far below any modelling error
            assert r["theta0"] == pytest.approx(th, abs=1e-9)
            assert r["delta0"] == pytest.approx(d, abs=1e-9)
            assert r["w0"] == pytest.approx(U * math.tan(th), abs=1e-9)
        assert r["theta0_deg"] == pytest.approx(math.degrees(r["theta0"]), rel=1e-12)
        # the within-limit flag against the stern limit itself
        assert r["within_limit"] == (abs(r["delta0"]) <= v.stern_limit)
    # 1 m/s needs about -17 deg, beyond the 13.6 deg limit (test_trim.py)
    assert rows[1.0]["within_limit"] is False and "stern limit" in rows[1.0]["reason"]
    assert rows[1.5]["within_limit"] is True and rows[1.5]["reason"] is None


def test_trim_text_marks_the_speed_without_trim(capsys):
    rc, out, err = run_cli(["trim", "--vehicle", "remus100", "--surge-range", "1:2:3"], capsys)
    assert rc == 0, err
    lines = out.splitlines()
    assert "remus100" in lines[0] and "13.6 deg" in lines[0]
    assert "[deg]" in lines[1] and "w0 [m/s]" in lines[1]
    body = lines[2:]
    assert len(body) == 3
    assert "no level trim within the stern limit" in body[0]  # 1 m/s
    assert all("no level trim" not in b for b in body[1:])  # 1.5 and 2 m/s


@pytest.mark.parametrize("bad", ["2:1", "1:2:0", "a:b", "1", "0:2"])
def test_bad_range_exits_2_with_one_line(bad, capsys):
    rc, out, err = run_cli(["trim", "--surge-range", bad], capsys)
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and "--surge-range" in err
