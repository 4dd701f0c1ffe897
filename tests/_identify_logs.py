"""Synthetic flight logs of a vehicle whose coefficients are known (the truth of identify tests).

The truth is REMUS 100 (Prestero 2001, :func:`auvcas.model.presets.remus100`) with four
coefficients off by known factors (+-30 %).  Logs come from the sampled-data closed loop
(PID autopilot at 10 Hz, so the logged stern angle is exactly held between samples)
integrated by CVODES (rtol 1e-10): an integrator independent of the fit's RK4 steps.
Noise: the cited sensor sigmas (:data:`auvcas.sim.sampled.DEFAULT_SIGMA`).
"""

from __future__ import annotations

import dataclasses

from auvcas.identify.synthetic import log_from_arrays
from auvcas.model.presets import remus100
from auvcas.sim.controllers import make_controller
from auvcas.sim.sampled import Realism, simulate_realistic
from auvcas.sim.scenarios import DepthCommand, scenario

#: Factors applied to the preset: the truth of the round trip.
FACTORS = {"Z_uw": 1.3, "M_uw": 0.7, "M_uq": 1.3, "M_uuds": 0.7}


def truth():
    v = remus100()
    return dataclasses.replace(
        v, name="truth", **{n: getattr(v, n) * f for n, f in FACTORS.items()}
    )


def trajectory(vehicle, duration=40.0, period=10.0, depths=(2.0, 4.0), speed=None):
    """Depth steps alternating between ``depths`` every ``period`` s, PID at 10 Hz, CVODES."""
    n = int(duration // period) + 1
    times = tuple(period * i for i in range(n))
    zs = tuple(depths[i % len(depths)] for i in range(n))
    sc = scenario(
        "nominal", vehicle=vehicle, surge=1.5, duration=duration, x0=(0.0, 0.0, 0.0, 0.0),
        depth_steps=DepthCommand(times=times, depths=zs, z0=0.0), design_vehicle=remus100(),
    )  # fmt: skip
    if speed is not None:
        sc = dataclasses.replace(sc, speed=speed)
    res = simulate_realistic(
        sc, make_controller("pid", sc), Realism(control_rate=10.0), backend="cvodes", dt=0.01
    )
    return {
        "t": res.t, "w": res.x[:, 0], "q": res.x[:, 1], "theta": res.x[:, 2], "z": res.x[:, 3],
        "delta": res.delta, "U": res.U,
    }  # fmt: skip


def log(columns, seed, **kw):
    return log_from_arrays(columns, rate=10.0, seed=seed, name=f"synthetic-{seed}", **kw)
