"""Monte Carlo campaigns: sampling law, batched C vs simulate(), determinism, replay, resume.

Truth sources: ``simulate()`` + :mod:`auvcas.sim.metrics` on the same sampled parameters (the
batch runs the same compiled ``cl_step``; only the order of its sums differs, hence 1e-9),
the mission loop ``auvcas_mission`` for the divergence index, the independent numpy loop
(:mod:`auvcas.bench.scipy_loop`) for the sampled signal terms, and the stated uniform law
(Kolmogorov-Smirnov) for the draws.
"""

from __future__ import annotations

import ctypes
import dataclasses
import json
import math
import threading

import numpy as np
import pytest
from scipy import stats

import auvcas
from auvcas.bench.scipy_loop import scipy_mission
from auvcas.campaign import montecarlo as mc
from auvcas.campaign.draws import (
    DRAW_NAMES,
    DRAWN_FIELDS,
    DrawLaw,
    draw_campaign,
    drawn_scenario,
    run_seeds,
)
from auvcas.campaign.metrics import RUN_METRICS, result_metrics
from auvcas.campaign.report import replay, worst_cases, write_campaign
from auvcas.core.paper import paper_gain
from auvcas.sim.metrics import run_status
from auvcas.sim.scenarios import DepthCommand, scenario

K3 = tuple(float(k) for k in paper_gain("uncertain"))
K2 = paper_gain("perturbed")
FAST = DepthCommand(times=(0.0, 3.0, 6.0), depths=(2.0, 8.0, 6.0))

#: batch vs simulate(): the same compiled step (states bit-identical); the integrals are
#: compensated sums in C and pairwise sums in numpy, ~1e-13 apart at 600 s.
TOL = 1e-9


def _spec(**kw) -> mc.CampaignSpec:
    base = {"scenario": "uncertain", "runs": 6, "seed": 11, "gain": K3}
    return mc.CampaignSpec(**(base | kw))


def _close(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= TOL


@pytest.mark.slow
@pytest.mark.parametrize(
    ("spec", "runs"),
    [
        (_spec(), 4),
        (_spec(scenario="perturbed", spread=0.5, seed=3), 2),
        (_spec(controller="foftsmc", gain=None, duration=120.0, seed=5), 2),
    ],
)
def test_batch_metrics_equal_simulate(spec, runs):
    """Per-run metrics and statuses of the batch vs simulate() + metrics, same draws."""
    res = mc.run_campaign(spec, workers=1)
    for i in range(runs):
        sc = res.plan.scenario_of(i)
        r = auvcas.simulate(sc, res.plan.controller, backend="c", dt=spec.dt)
        ref = result_metrics(r, sc.controller_vehicle.stern_limit)
        for j, name in enumerate(RUN_METRICS):
            assert _close(res.metrics[i, j], ref[name]), (i, name, res.metrics[i, j], ref[name])
        assert res.status[i] == str(run_status(r)[0])
    # the draws reach the plant: runs differ from each other and from the nominal run
    assert len({round(float(v), 6) for v in res.column("iae")}) == spec.runs
    assert not np.any(res.column("iae") == res.nominal.metrics[0, RUN_METRICS.index("iae")])


@pytest.mark.slow
def test_sampled_signals_match_the_independent_loop():
    """Random omega amplitude/phase and Delta frequencies/phases: rk4 vs the numpy loop
    (DOP853, rtol 1e-11) and c (incremental trig in C) vs rk4 (numpy trig).

    The loop saturates (12 % of the samples), which costs RK4 its order at the kinks: the
    gap to DOP853 is 1.1e-6 at dt = 0.01 s, 3.8e-7 at 0.005 s and 3.4e-8 at 0.0025 s
    (measured), so the bound is 1e-7 at dt = 0.0025 s.  c vs rk4: same step, the trig
    input by rotation vs numpy sin/cos (~1e-13), hence 1e-9.
    """
    base = scenario("uncertain", gain=K2, depth_steps=FAST, duration=9.0)
    unc = dataclasses.replace(base.uncertainty, N=3 * np.asarray(base.uncertainty.N))
    base = dataclasses.replace(base, uncertainty=unc)
    sc = dataclasses.replace(
        base,
        disturbance=dataclasses.replace(base.disturbance, amplitude=1.3, phase=0.7),
        uncertainty=dataclasses.replace(unc, frequencies=(0.4, 2.7, 1.9), phases=(1, 2, 3)),
    )
    dt = 0.0025
    r = auvcas.simulate(sc, backend="rk4", dt=dt)
    _, x = scipy_mission(sc, K2, dt=dt, duration=9.0, method="DOP853", rtol=1e-11, atol=1e-12)
    assert np.max(np.abs(x - r.x)) <= 1e-7
    assert np.max(np.abs(auvcas.simulate(sc, backend="c", dt=dt).x - r.x)) <= 1e-9
    # and the signals do change the loop (so the comparison above can fail)
    assert np.max(np.abs(auvcas.simulate(base, backend="rk4", dt=dt).x - r.x)) > 1e-5


@pytest.mark.slow
def test_draws_lie_in_their_bounds_and_follow_the_law():
    """Every column within its bounds; KS against the stated uniform law (p > 1e-4 per
    column, 34 columns: a 0.3 % family-wise false-alarm rate for a correct sampler)."""
    law = DrawLaw(0.3)
    s = draw_campaign(2000, 123, law)
    for j, (name, (lo, hi)) in enumerate(law.bounds().items()):
        assert DRAW_NAMES[j] == name
        col = s.values[:, j]
        assert np.all((col >= lo) & (col <= hi)), name
        p = stats.kstest(col, stats.uniform(loc=lo, scale=hi - lo).cdf).pvalue
        assert p > 1e-4, (name, p)
    # the KS test does reject a wrong law (the sampler's spread is 0.3, not 0.2)
    wrong = stats.uniform(loc=0.8, scale=0.4).cdf
    assert stats.kstest(s.values[:, 0], wrong).pvalue < 1e-6


def test_sampled_vehicle_keeps_signs_and_ties_weight_to_mass():
    v = auvcas.model.presets.remus100()
    sc = scenario("uncertain", vehicle=v, surge=v.nominal_speed, gain=K3)
    row = draw_campaign(1, 9, DrawLaw(0.9)).row(0)
    out = drawn_scenario(sc, row)
    for f in DRAWN_FIELDS:
        assert getattr(out.vehicle, f) == getattr(v, f) * row[f"k_{f}"]
        assert np.sign(getattr(out.vehicle, f)) == np.sign(getattr(v, f))
    assert out.vehicle.weight == v.weight * row["k_mass"]
    assert out.vehicle.buoyancy == v.buoyancy * row["k_mass"]
    assert out.controller_vehicle == v  # the controller keeps the preset
    assert out.disturbance.amplitude == row["omega_amplitude"]
    assert out.uncertainty.frequencies == tuple(row[f"delta_freq_{i}"] for i in (1, 2, 3))


def test_seeds_do_not_depend_on_the_number_of_runs():
    """Run i's seed and draws are SeedSequence(seed).spawn(n)[i]: a prefix of a larger
    campaign is the smaller campaign, so chunking and workers cannot change them."""
    np.testing.assert_array_equal(run_seeds(5, 7), run_seeds(5, 20)[:7])
    a = draw_campaign(7, 5, DrawLaw()).values
    np.testing.assert_array_equal(a, draw_campaign(20, 5, DrawLaw()).values[:7])
    assert not np.array_equal(a, draw_campaign(7, 6, DrawLaw()).values)


@pytest.mark.slow
def test_same_seed_same_numbers_for_any_thread_count():
    spec = _spec(runs=mc.CHUNK_SIZE + 7, duration=30.0)
    plan = mc.plan_campaign(spec)
    d1 = mc.campaign_digest(mc.run_campaign(plan, workers=1))
    d2 = mc.campaign_digest(mc.run_campaign(plan, workers=2))
    assert d1 == d2
    other = mc.campaign_digest(mc.run_campaign(dataclasses.replace(spec, seed=12), workers=2))
    assert other != d1


@pytest.mark.slow
def test_dask_local_cluster_equals_the_thread_pool():
    """LocalCluster, 2 worker processes: bit-identical to the thread pool."""
    from dask.distributed import Client, LocalCluster

    spec = _spec(runs=mc.CHUNK_SIZE + 3, duration=20.0)
    plan = mc.plan_campaign(spec)
    ref = mc.run_campaign(plan, workers=2)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:  # fmt: skip
        got = mc.run_campaign(plan, client=client)
    assert got.engine == "dask" and got.workers == 2
    assert mc.campaign_digest(got) == mc.campaign_digest(ref)


def test_diverged_runs_are_data():
    """A NaN coefficient (run 1) and a state beyond the divergence limit (run 2): status
    diverged with the time of the mission loop's divergence index; run 0 is untouched."""
    plan = mc.plan_campaign(_spec(runs=3, duration=5.0))
    ch = plan.chunk(0)
    pp, X0 = ch.pp.copy(), ch.X0.copy()
    from auvcas.model.vehicle import VEHICLE_LAYOUT

    pp[1, VEHICLE_LAYOUT.slice("A_x").start] = np.nan  # the heave row's cos(theta) coefficient
    X0[2, 0] = 2e12  # beyond DIVERGED_LIMIT (1e12)
    bad = dataclasses.replace(ch, pp=pp, X0=X0)
    out = mc.run_chunk(plan._common, bad)
    good = mc.run_chunk(plan._common, ch)
    assert list(out.status) == [good.status[0], "diverged", "diverged"]
    np.testing.assert_array_equal(out.metrics[0], good.metrics[0])
    from auvcas.codegen import mission_lib as c_backend
    from auvcas.sim.closed_loop import DIVERGED_LIMIT, build_closed_loop

    cl = build_closed_loop(plan.base, plan.controller)
    lib = c_backend.compiled_mission(cl.key, cl.step, cl.output, DIVERGED_LIMIT, cl.signals)
    cm = plan._common
    for r in (1, 2):
        k = lib.run(X0[r], cm.t[:-1], cm.dt, cm.z_ref[:-1], cm.U, cm.t[-1], cm.z_ref[-1],
                    ch.pc[r], pp[r])[3]  # fmt: skip
        assert k >= 0
        assert out.metrics[r, RUN_METRICS.index("diverged_at_s")] == cm.t[k]
        assert np.all(np.isnan(out.metrics[r, :-1]))
    res = mc.CampaignResult(plan, out.metrics, out.status, out.z, good, 1.0, "threads", 1)
    assert worst_cases(res)["diverged"] == 1
    assert json.loads(json.dumps(res.summary(), default=float))["diverged"] == 2


def _timing_free(summary: dict) -> dict:
    return {k: v for k, v in summary.items()
            if k not in ("wall_s", "runs_per_s", "resumed_chunks", "workers")}  # fmt: skip


@pytest.mark.slow
def test_resume_after_an_interruption_gives_the_same_files(tmp_path):
    spec = _spec(runs=2 * mc.CHUNK_SIZE + 5, duration=10.0)
    plan = mc.plan_campaign(spec)
    full = write_campaign(mc.run_campaign(plan, workers=2), tmp_path / "full", figures=False)
    part = tmp_path / "part"
    with pytest.raises(mc.CampaignInterrupted, match="1 of 3 chunks"):
        mc.run_campaign(plan, workers=1, out=part, max_chunks=1)
    assert len(list((part / "chunks").glob("chunk_*.npz"))) == 1
    res = mc.run_campaign(plan, workers=2, out=part, resume=True)
    assert res.resumed_chunks == 1
    write_campaign(res, part, figures=False)
    assert (part / "runs.csv").read_bytes() == (full / "runs.csv").read_bytes()
    a = json.loads((part / "summary.json").read_text())
    b = json.loads((full / "summary.json").read_text())
    assert _timing_free(a) == _timing_free(b)
    with pytest.raises(ValueError, match="different campaign"):
        mc.run_campaign(dataclasses.replace(spec, seed=99), out=part, resume=True)


def test_a_stop_request_keeps_finished_chunks(tmp_path):
    """What SIGINT/SIGTERM do (stop_on_signals sets the event): no new chunk starts."""
    stop = threading.Event()
    spec = _spec(runs=4 * mc.CHUNK_SIZE, duration=5.0)
    with pytest.raises(mc.CampaignInterrupted) as exc:
        mc.run_campaign(spec, workers=1, out=tmp_path, stop=stop,
                        progress=lambda done, total: stop.set())  # fmt: skip
    kept = len(list((tmp_path / "chunks").glob("chunk_*.npz")))
    assert 1 <= kept == exc.value.done < 4


@pytest.mark.slow
def test_replay_equals_the_batch(tmp_path):
    res = mc.run_campaign(_spec(runs=5, spread=0.6), workers=2)
    write_campaign(res, tmp_path, figures=False)
    cases = sorted(p.stem for p in (tmp_path / "worst").glob("*.json"))
    assert cases == ["max_depth_error", "settling"]
    for case in cases:
        rep = replay(tmp_path / "worst" / f"{case}.json")
        assert rep.max_abs_diff <= TOL
        assert rep.index == worst_cases(res)[case]
    from auvcas.cli import main

    assert main(["simulate", "--replay", str(tmp_path / "worst" / "settling.json")]) == 0
    assert (tmp_path / "worst" / "settling.png").stat().st_size > 0


def _fastmath_lib(tmp_path, body: str):
    """A library of ``body`` compiled after ``#include "auvcas_fastmath.h"``; (lib, double*)."""
    from importlib import resources

    from auvcas.codegen import compiler as codegen

    header = (resources.files("auvcas.codegen") / "c" / "auvcas_fastmath.h").read_text()
    files = {"f.c": '#include "auvcas_fastmath.h"\n' + body, "auvcas_fastmath.h": header}
    lib = codegen.load_library(codegen.build_library(files, cache=tmp_path))
    return lib, ctypes.POINTER(ctypes.c_double)


def test_fast_tanh(tmp_path):
    """auvcas_fastmath.h's tanh vs numpy's (glibc) on 2e5 points and the special values:
    absolute error <= 3e-16 (its stated bound: one exp rounding carried through
    (1 - t)/(1 + t)), exact at 0 and +/-inf, NaN for NaN, the sign of -0 kept."""
    lib, P = _fastmath_lib(tmp_path, (
        "void many(const double *x, double *y, long long n) {\n"
        "  long long i;\n  for (i = 0; i < n; ++i) y[i] = tanh(x[i]);\n}\n"
    ))  # fmt: skip
    lib.many.argtypes = [P, P, ctypes.c_longlong]
    rng = np.random.default_rng(0)
    tiny = np.sign(rng.uniform(-1, 1, 100_000)) * 10.0 ** rng.uniform(-12, 1.5, 100_000)
    x = np.concatenate([rng.uniform(-1, 1, 50_000), rng.uniform(-25, 25, 50_000), tiny,
                        [0.0, -0.0, np.inf, -np.inf, np.nan, 1e-300, 710.0, -710.0]])  # fmt: skip
    y = np.empty_like(x)
    lib.many(x.ctypes.data_as(P), y.ctypes.data_as(P), x.size)
    fin = np.isfinite(x)
    assert np.max(np.abs(y[fin] - np.tanh(x[fin]))) <= 3e-16
    assert y[-8] == 0.0 and not np.signbit(y[-8]) and np.signbit(y[-7])
    assert y[-6] == 1.0 and y[-5] == -1.0 and np.isnan(y[-4])


def test_inline_fmax_fmin_follow_c99(tmp_path):
    """auvcas_fastmath.h's inline fmax/fmin vs numpy.fmax/fmin (the C99 rule: a NaN argument
    loses to a number; NaN only if both are NaN) on random pairs with NaN, +/-inf and ties:
    exact equality, since both pick one of the two arguments."""
    lib, P = _fastmath_lib(tmp_path, (
        "void both(const double *a, const double *b, double *hi, double *lo, long long n) {\n"
        "  long long i;\n"
        "  for (i = 0; i < n; ++i) { hi[i] = fmax(a[i], b[i]); lo[i] = fmin(a[i], b[i]); }\n}\n"
    ))  # fmt: skip
    lib.both.argtypes = [P, P, P, P, ctypes.c_longlong]
    rng = np.random.default_rng(1)
    pool = np.array([np.nan, np.inf, -np.inf, 0.0, 1.0, -1.0, 2.5])
    a = np.concatenate([rng.uniform(-3, 3, 1000), rng.choice(pool, 1000)])
    b = np.concatenate([rng.uniform(-3, 3, 1000), rng.choice(pool, 1000)])
    hi, lo = np.empty_like(a), np.empty_like(a)
    lib.both(*(v.ctypes.data_as(P) for v in (a, b, hi, lo)), a.size)
    np.testing.assert_array_equal(hi, np.fmax(a, b))
    np.testing.assert_array_equal(lo, np.fmin(a, b))
