"""cl_step4 (auvcas.codegen.vector_step): the step of four runs on GCC vector types.

Truth source: CasADi's own evaluation of the same Function (its virtual machine), lane by
lane.  The lanes run the very instructions of the Function, so they agree to round-off
(FMA contraction of the compiled code, 1e-12 here); the special values of the masked
operations (NaN, infinities, signed zeros) are compared exactly."""

from __future__ import annotations

import ctypes
import math
from importlib import resources

import casadi as ca
import numpy as np
import pytest

from auvcas.codegen import compiler as codegen
from auvcas.codegen.vector_step import LANES, VECTOR_FILE, VMATH_FILE, vector_step_source
from auvcas.core.paper import paper_gain
from auvcas.sim.closed_loop import build_closed_loop, scenario_controller, step_trig
from auvcas.sim.controllers import make_controller
from auvcas.sim.scenarios import scenario

pytestmark = pytest.mark.skipif(codegen.find_compiler() is None, reason="needs a C compiler")

_P = ctypes.POINTER(ctypes.c_double)


def _library(f: ca.Function, tmp_path, atan: str = "libm", flags=None):
    """``f`` renamed ``cl_step`` with its cl_step4, compiled; returns the loaded library."""
    step = ca.Function("cl_step", [f.sx_in(i) for i in range(f.n_in())], f.call(f.sx_in()))
    files = codegen.generate([step], "auvcas_cl")
    pkg = resources.files("auvcas.codegen") / "c"
    for name in ("auvcas_fastmath.h", VMATH_FILE):
        files[name] = (pkg / name).read_text()
    src = files["auvcas_cl.c"]
    files["auvcas_cl.c"] = src.replace(
        "#include <math.h>\n", '#include <math.h>\n#include "auvcas_fastmath.h"\n', 1
    )
    files[VECTOR_FILE] = vector_step_source(step, "auvcas_cl.h", atan)
    lib = codegen.load_library(codegen.build_library(files, cache=tmp_path, flags=flags))
    lib.cl_step4.argtypes = [ctypes.POINTER(_P), ctypes.POINTER(_P)]
    return lib, step, files[VECTOR_FILE]


def _lanes(lib, step: ca.Function, inputs: list[list[np.ndarray]]) -> list[list[np.ndarray]]:
    """cl_step4 on ``inputs[lane][i]``; returns ``out[lane][j]``."""
    keep = []
    ins = (_P * (step.n_in() * LANES))()
    for i in range(step.n_in()):
        for lane in range(LANES):
            a = np.ascontiguousarray(inputs[lane][i], dtype=float).ravel()
            keep.append(a)
            ins[i * LANES + lane] = a.ctypes.data_as(_P)
    outs = [[np.full(step.nnz_out(j), -7.0) for j in range(step.n_out())] for _ in range(LANES)]
    ptrs = (_P * (step.n_out() * LANES))()
    for j in range(step.n_out()):
        for lane in range(LANES):
            ptrs[j * LANES + lane] = outs[lane][j].ctypes.data_as(_P)
    assert lib.cl_step4(ins, ptrs) == 0
    return outs


def _has_libmvec() -> bool:
    return codegen.libmvec_available(codegen._command(None), codegen.CFLAGS)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("controller", "atan"),
    [("hinf", "libm"), ("foftsmc", "libm"), ("pid", "libm"), ("hinf", "libmvec")],
)
def test_lanes_equal_the_closed_loop_step(controller, atan, tmp_path):
    """Also with glibc's vector atan: its <= 3 ulp (see the atan test below) on
    atan's values of order 1 stays far inside the 1e-12 of FMA contraction."""
    sc = scenario("uncertain", gain=paper_gain("uncertain"))
    ctrl = make_controller(controller, sc) if controller != "hinf" else scenario_controller(sc)
    cl = build_closed_loop(sc, ctrl)
    lib, step, src = _library(cl.step, tmp_path, atan)
    assert ("auvcas_v4_atan(&w" in src) == (atan == "libmvec")
    assert "&& 1" in src  # the vector path, not the fallback
    rng = np.random.default_rng(2)
    inputs = []
    for _ in range(LANES):
        t, dt = rng.uniform(0, 500), 0.01
        pp = cl.pp * (1 + 0.1 * rng.uniform(-1, 1, cl.pp.size))
        inputs.append([cl.X0 + rng.normal(0, 0.2, cl.X0.size), [t], [dt], [rng.uniform(0, 9)],
                       rng.uniform(1.0, 2.5, 3), cl.pc, pp,
                       step_trig(np.array([t]), np.array([dt]), pp)[:, 0]])  # fmt: skip
    got = _lanes(lib, step, inputs)
    for lane in range(LANES):
        ref = step(*inputs[lane])
        for j in range(step.n_out()):
            np.testing.assert_allclose(got[lane][j], np.asarray(ref[j]).ravel(), rtol=1e-12,
                                       atol=1e-12)  # fmt: skip


@pytest.mark.slow
def test_masked_operations_follow_casadi_on_special_values(tmp_path):
    """fabs, comparisons, not, if_else_zero, fmin/fmax (C99 NaN rule) and sin/cos/atan/tanh
    on NaN, +/-inf, +/-0 and ordinary numbers: equal to CasADi's evaluation, NaN included."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    outs = [
        ca.fabs(x),
        x < y,
        x <= y,
        ca.logic_not(x),
        ca.if_else(x, y, 0),
        ca.fmax(x, y),
        ca.fmin(x, y),
        ca.sin(x) + ca.cos(x),
        ca.atan(x),
        ca.tanh(x),
        x * y - x / (y + 3),
    ]
    f = ca.Function("f", [x, y], [ca.vertcat(*outs)])
    lib, step, src = _library(f, tmp_path)
    assert "&& 1" in src
    pool = np.array([np.nan, np.inf, -np.inf, 0.0, -0.0, 1.5, -2.0, 0.3])
    rng = np.random.default_rng(4)
    for _ in range(40):
        inputs = [[[rng.choice(pool)], [rng.choice(pool)]] for _ in range(LANES)]
        got = _lanes(lib, step, inputs)
        for lane in range(LANES):
            ref = np.asarray(f(*inputs[lane])).ravel()
            exact = ref[:7]  # selections and masks: exact, NaN where CasADi has NaN
            np.testing.assert_array_equal(got[lane][0][:7], exact)
            np.testing.assert_allclose(got[lane][0][7:], ref[7:], rtol=1e-15, atol=4e-16)


def test_an_unsupported_instruction_falls_back_to_four_scalar_steps(tmp_path):
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [ca.erf(x) + x])
    lib, step, src = _library(f, tmp_path)
    assert "&& 0" in src  # no vector body: cl_step4 calls cl_step per lane
    inputs = [[[v]] for v in (0.1, -1.0, 2.0, 0.0)]
    got = _lanes(lib, step, inputs)
    for lane in range(LANES):
        assert got[lane][0][0] == float(f(inputs[lane][0][0]))


@pytest.mark.slow
def test_vector_sincos_is_within_an_ulp_or_two(tmp_path):
    """auvcas_v4_sincos against mpmath (50 digits): <= 1 ulp for |x| <= 30 and <= 2 ulp up to
    1e5 (its stated bounds: Cody-Waite reduction, Taylor to r^17); sin(-0) = -0, and lanes
    beyond 1e5 or not finite go to libm (compared with numpy exactly)."""
    import mpmath

    mpmath.mp.dps = 50
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [ca.vertcat(ca.sin(x), ca.cos(x))])
    lib, step, src = _library(f, tmp_path)
    assert "auvcas_v4_sincos(&w" in src
    rng = np.random.default_rng(9)
    pts = np.concatenate([rng.uniform(-30, 30, 1200), rng.uniform(-1e5, 1e5, 400),
                          np.pi / 2 * np.arange(-6, 7), [0.0, -0.0, 1e-300, -1e-300]])  # fmt: skip
    pts = np.concatenate([pts, np.zeros((-pts.size) % LANES)])
    for start in range(0, pts.size, LANES):
        xs = pts[start : start + LANES]
        got = _lanes(lib, step, [[[v]] for v in xs])
        for lane, v in enumerate(xs):
            s, c = got[lane][0]
            ref_s, ref_c = float(mpmath.sin(v)), float(mpmath.cos(v))
            bound = 1.0 if abs(v) <= 30 else 2.0
            assert abs(s - ref_s) <= bound * np.spacing(abs(ref_s)), (v, s, ref_s)
            assert abs(c - ref_c) <= bound * np.spacing(abs(ref_c)), (v, c, ref_c)
            if v == 0.0:
                assert np.signbit(s) == np.signbit(v) and c == 1.0
    special = np.array([np.nan, np.inf, -np.inf, 3e5])
    got = _lanes(lib, step, [[[v]] for v in special])
    with np.errstate(invalid="ignore"):
        ref = np.stack([np.sin(special), np.cos(special)], axis=1)
    np.testing.assert_array_equal(np.array([g[0] for g in got]), ref)


def test_vector_tanh_matches_the_scalar_bound(tmp_path):
    """auvcas_v4_tanh against numpy's tanh (glibc): absolute error <= 3e-16, the bound of
    the scalar auvcas_tanh (one exp rounding through (1 - t)/(1 + t)); exact at 0 with its
    sign, +/-1 at +/-inf and beyond +/-354 (the clamp of -2|x| at -708), NaN for NaN."""
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [ca.tanh(x)])
    lib, step, src = _library(f, tmp_path)
    assert "auvcas_v4_tanh(&w" in src
    rng = np.random.default_rng(10)
    tiny = np.sign(rng.uniform(-1, 1, 400)) * 10.0 ** rng.uniform(-12, 1.5, 400)
    pts = np.concatenate([rng.uniform(-1, 1, 800), rng.uniform(-25, 25, 800), tiny,
                          [0.0, -0.0, np.inf, -np.inf, 400.0, -400.0, 1e-300, 354.5]])  # fmt: skip
    for start in range(0, pts.size, LANES):
        xs = pts[start : start + LANES]
        got = np.array([g[0][0] for g in _lanes(lib, step, [[[v]] for v in xs])])
        assert np.max(np.abs(got - np.tanh(xs))) <= 3e-16, xs
        assert np.array_equal(np.signbit(got[xs == 0]), np.signbit(xs[xs == 0]))
    got = np.array([g[0][0] for g in _lanes(lib, step, [[[v]] for v in (np.nan, 1.0, -1.0, 0)])])
    assert np.isnan(got[0]) and abs(got[1] - np.tanh(1.0)) <= 3e-16


@pytest.mark.slow
@pytest.mark.skipif(not _has_libmvec(), reason="needs glibc's libmvec and AVX2")
def test_libmvec_atan_is_within_a_few_ulp(tmp_path):
    """_ZGVdN4v_atan against mpmath (50 digits): <= 3 ulp (glibc's accuracy goal for libmvec
    is 4 ulp; measured here, it differs from libm's correctly-rounded-or-1-ulp atan by <= 2
    ulp), odd with atan(-0) = -0, +/-pi/2 at +/-inf, NaN for NaN."""
    import mpmath

    mpmath.mp.dps = 50
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [ca.atan(x)])
    lib, step, src = _library(f, tmp_path, "libmvec")
    assert "auvcas_v4_atan(&w" in src
    rng = np.random.default_rng(11)
    tiny = np.sign(rng.uniform(-1, 1, 200)) * 10.0 ** rng.uniform(-300, 300, 200)
    pts = np.concatenate([rng.uniform(-4, 4, 1200), rng.uniform(-1e4, 1e4, 200), tiny,
                          [0.0, -0.0, 1.0, -1.0, 1e-310, 2.5e-16]])  # fmt: skip
    pts = np.concatenate([pts, np.zeros((-pts.size) % LANES)])
    for start in range(0, pts.size, LANES):
        xs = pts[start : start + LANES]
        got = _lanes(lib, step, [[[v]] for v in xs])
        for lane, v in enumerate(xs):
            y, ref = got[lane][0][0], float(mpmath.atan(v))
            assert abs(y - ref) <= 3 * np.spacing(abs(ref)), (v, y, ref)
            assert np.signbit(y) == np.signbit(v)
    got = [g[0][0] for g in _lanes(lib, step, [[[v]] for v in (np.nan, np.inf, -np.inf, 0.5)])]
    assert np.isnan(got[0])
    assert got[1] == math.pi / 2 and got[2] == -math.pi / 2  # pi/2 rounded: the double nearest


@pytest.mark.slow
def test_libmvec_request_without_avx2_falls_back_to_libm(tmp_path):
    """A build that cannot use libmvec (the portable flags: no AVX2) computes the requested
    vector atan with libm lane by lane: bit-equal to Python's math.atan (the same libm)."""
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [ca.atan(x)])
    lib, step, src = _library(f, tmp_path, "libmvec", flags=codegen.PORTABLE_CFLAGS)
    assert "auvcas_v4_atan(&w" in src
    xs = np.random.default_rng(12).uniform(-5, 5, 64)
    for start in range(0, xs.size, LANES):
        got = _lanes(lib, step, [[[v]] for v in xs[start : start + LANES]])
        assert [g[0][0] for g in got] == [math.atan(v) for v in xs[start : start + LANES]]


def test_libmvec_marker_is_the_compilers(tmp_path):
    """vector_step and compiler sit on one floor (no imports between them): the marker line
    the one writes is the one the other looks for, and only a marked source gets -lmvec."""
    from auvcas.codegen import vector_step

    assert vector_step.LIBMVEC_MARKER == codegen.LIBMVEC_MARKER
    with pytest.raises(ValueError, match="atan"):
        vector_step_source(ca.Function("cl_step", [], []), "h.h", "fast")
    cmd = codegen._command(None)
    plain = codegen._with_libmvec({"a.c": "int x;"}, cmd, codegen.CFLAGS)
    marked = codegen._with_libmvec({"a.c": codegen.LIBMVEC_MARKER}, cmd, codegen.CFLAGS)
    assert plain == codegen.CFLAGS
    assert marked == (
        (*codegen.CFLAGS, *codegen.LIBMVEC_FLAGS) if _has_libmvec() else codegen.CFLAGS
    )
