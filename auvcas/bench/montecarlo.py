"""Benchmark of Monte Carlo campaigns (``auvcas bench --montecarlo``).

Measured in one process, on the uncertain scenario with the paper's Case-3 H-inf gain
(600-s missions, dt = 0.01 s): missions per second on one worker thread, the speed-up from
one to two threads, the full campaign on two threads, the overhead of a two-process Dask
``LocalCluster`` (its start-up, and its campaign time over the thread pool's), and the
ratio against a plain ``scipy.integrate.solve_ivp`` loop (:mod:`auvcas.bench.scipy_loop`, RK45,
rtol 1e-6) on a sample of the same runs.  Each time is the median of ``repeats`` runs.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from typing import Any

from auvcas.bench.cycles import cpu_model, cycles_per_second
from auvcas.campaign.montecarlo import CampaignSpec, plan_campaign, run_campaign
from auvcas.core._timing import median_seconds
from auvcas.core.paper import paper_gain

__all__ = ["MonteCarloBench", "run_montecarlo_benchmark"]


@dataclass(frozen=True)
class MonteCarloBench:
    """Results of :func:`run_montecarlo_benchmark` (seconds are medians).

    Attributes
    ----------
    runs : int
        Missions of the full campaign.
    campaign_s : float
        Wall time of the full campaign on 2 threads [s] (sampling and statistics included,
        files and figures excluded).
    missions_per_s_1 : float
        Missions per second on 1 thread (missions/s per core).
    missions_per_s_2 : float
        Missions per second on 2 threads.
    speedup_2 : float
        ``missions_per_s_2 / missions_per_s_1``.
    cpu_ms_per_mission : float
        CPU time per mission on 1 thread [ms] (process time; includes packing and
        statistics).
    dask_start_s : float
        Start-up of a 2-process LocalCluster and its client [s].
    dask_campaign_s : float
        The ``small`` campaign on that cluster (workers warm) [s].
    threads_campaign_s : float
        The same campaign on 2 threads [s].
    scipy_s_per_mission : float
        ``solve_ivp`` seconds per mission, on ``scipy_sample`` of the runs.
    scipy_ratio : float
        ``scipy_s_per_mission`` over the 1-thread batch seconds per mission.
    small, scipy_sample, repeats : int
    ns_per_lane_step : float
        ``cpu_ms_per_mission`` over the mission's steps [ns]: the CPU time of one run's
        closed-loop step (RK4 step of the 4-lane batch, metrics and packing included).
    clock_hz : float
        The process's clock [Hz], calibrated right before
        (:func:`auvcas.bench.cycles.cycles_per_second`).
    cycles_per_lane_step : float
        ``ns_per_lane_step * clock_hz``: comparable across machines, unlike the times.
    cpu : str
        The CPU's model name.
    """

    runs: int
    campaign_s: float
    missions_per_s_1: float
    missions_per_s_2: float
    speedup_2: float
    cpu_ms_per_mission: float
    dask_start_s: float
    dask_campaign_s: float
    threads_campaign_s: float
    scipy_s_per_mission: float
    scipy_ratio: float
    small: int
    scipy_sample: int
    repeats: int
    ns_per_lane_step: float
    clock_hz: float
    cycles_per_lane_step: float
    cpu: str

    def to_dict(self) -> dict[str, Any]:
        """JSON form."""
        return asdict(self)


def run_montecarlo_benchmark(
    runs: int = 1000, small: int = 200, scipy_sample: int = 3, repeats: int = 3, dask: bool = True
) -> MonteCarloBench:
    """Time campaigns of the uncertain scenario (see the module docstring).

    Parameters
    ----------
    runs : int
        Missions of the full 2-thread campaign (target: 1000 in <= 5 s).
    small : int
        Missions of the 1- vs 2-thread and Dask comparisons.
    scipy_sample : int
        Runs also integrated with ``solve_ivp``.
    repeats : int
        Timed repetitions (median), >= 1.
    dask : bool
        Measure the LocalCluster (needs ``dask.distributed``).
    """
    if min(runs, small, scipy_sample, repeats) < 1:
        raise ValueError("runs, small, scipy_sample and repeats must be >= 1")
    gain = tuple(float(k) for k in paper_gain("uncertain"))
    spec = CampaignSpec(scenario="uncertain", runs=small, seed=0, gain=gain)
    plan = plan_campaign(spec)
    run_campaign(plan, workers=2)  # compile and warm up
    t1 = median_seconds(lambda: run_campaign(plan, workers=1), repeats)
    hz = cycles_per_second()
    c0 = time.process_time()
    run_campaign(plan, workers=1)
    cpu = (time.process_time() - c0) / small
    ns_step = cpu / round(plan.duration / plan.dt) * 1e9
    t2 = median_seconds(lambda: run_campaign(plan, workers=2), repeats)
    full = CampaignSpec(scenario="uncertain", runs=runs, seed=0, gain=gain)
    campaign_s = median_seconds(lambda: run_campaign(full, workers=2), repeats)
    dask_start = dask_s = float("nan")
    if dask:
        from dask.distributed import Client, LocalCluster

        t0 = time.perf_counter()
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                               dashboard_address=None)  # fmt: skip
        client = Client(cluster)
        dask_start = time.perf_counter() - t0
        try:
            run_campaign(plan, client=client)  # workers compile / load their library
            dask_s = median_seconds(lambda: run_campaign(plan, client=client), repeats)
        finally:
            client.close()
            cluster.close()
    from auvcas.bench.scipy_loop import scipy_mission  # scipy.integrate only when timed

    K = plan.base.gain

    def _scipy() -> None:
        for i in range(scipy_sample):
            scipy_mission(plan.scenario_of(i), K, dt=plan.dt, duration=plan.duration)

    scipy_s = median_seconds(_scipy, 1) / scipy_sample
    return MonteCarloBench(
        runs=runs,
        campaign_s=campaign_s,
        missions_per_s_1=small / t1,
        missions_per_s_2=small / t2,
        speedup_2=t1 / t2,
        cpu_ms_per_mission=cpu * 1e3,
        dask_start_s=dask_start,
        dask_campaign_s=dask_s,
        threads_campaign_s=t2,
        scipy_s_per_mission=scipy_s,
        scipy_ratio=scipy_s / (t1 / small),
        small=small,
        scipy_sample=scipy_sample,
        repeats=repeats,
        ns_per_lane_step=ns_step,
        clock_hz=hz,
        cycles_per_lane_step=ns_step * 1e-9 * hz,
        cpu=cpu_model(),
    )
