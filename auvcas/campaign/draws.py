"""Seeded random missions of a Monte Carlo campaign: the draw law and its draws.

One run of a campaign is the base scenario with, drawn independently (:class:`DrawLaw`):

* every vehicle coefficient of :data:`DRAWN_FIELDS` (hydrodynamic derivatives, added
  masses, mass, inertia, centres of gravity and buoyancy) multiplied by its own factor
  ``U[1 - spread, 1 + spread]``: a coefficient never changes sign, and one that is zero
  in the preset stays zero.  Weight and buoyancy follow the mass factor (``W = m g`` and the
  preset's buoyancy ratio ``B / W`` are kept, so the net buoyancy keeps its sign and
  fraction); the stern limit and the speed range are the actuator's and are not sampled;
* the disturbance ``omega(t) = A sin(t + phi) (1, 1, 1)``: ``A ~ U[AMPLITUDE_RANGE]``,
  ``phi ~ U[0, 2 pi)``;
* the uncertainty realisation ``Delta(t) = diag(sin(f_i t + phi_i))`` (so ``||Delta(t)||_2
  <= 1``): ``f_i ~ U[DELTA_FREQ_RANGE]`` rad/s, ``phi_i ~ U[0, 2 pi)``;
* the initial state: the base ``x0`` plus ``U[-b, b]`` per entry, ``b`` =
  :data:`X0_BOX` ``(w [m/s], q [rad/s], theta [rad], z [m])``.

Signal values are drawn for every run whatever the scenario (a scenario without a
disturbance or uncertainty ignores them), so that the draws of a run do not depend on it.
Run ``i`` of a campaign with seed ``s`` uses
``numpy.random.default_rng(run_seed)`` with ``run_seed =
SeedSequence(s).spawn(n)[i].generate_state(1, uint64)[0]``, drawn in the order of
:data:`DRAW_NAMES`: the same seed gives the same values whatever the chunking, the number
of workers or the engine.  The controller keeps the preset vehicle (``design_vehicle``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from auvcas.core._deprecate import deprecated_getattr
from auvcas.sim.scenarios import Scenario

__all__ = [
    "AMPLITUDE_RANGE",
    "DELTA_FREQ_RANGE",
    "DRAWN_FIELDS",
    "DRAW_NAMES",
    "X0_BOX",
    "CampaignDraws",
    "DrawLaw",
    "run_seeds",
    "draw_campaign",
    "drawn_scenario",
]

#: Vehicle fields multiplied by an independent factor ``U[1 - spread, 1 + spread]``.
DRAWN_FIELDS: tuple[str, ...] = (
    "mass", "inertia_y", "Z_wdot", "M_qdot", "Z_qdot", "M_wdot",
    "Z_uw", "Z_uq", "M_uw", "M_uq", "Z_uuds", "M_uuds",
    "Z_ww", "Z_qq", "M_ww", "M_qq", "x_G", "z_G", "x_B", "z_B",
)  # fmt: skip

#: Range of the disturbance amplitude factor A of ``omega(t) = A sin(t + phi) (1, 1, 1)``.
AMPLITUDE_RANGE = (0.5, 1.5)
#: Range of the frequencies of the diagonal entries of Delta(t) [rad/s].
DELTA_FREQ_RANGE = (0.1, 3.0)
#: Half-widths of the initial-state box around the base x0: w [m/s], q [rad/s],
#: theta [rad], z [m].
X0_BOX = (0.05, 0.05, 0.05, 0.5)

#: Columns of a campaign's draws, in the order they are drawn (``dx0_*``: offsets of the
#: initial state from the base x0, not the initial state itself).
DRAW_NAMES: tuple[str, ...] = (
    *(f"k_{f}" for f in DRAWN_FIELDS),
    "omega_amplitude", "omega_phase",
    "delta_freq_1", "delta_freq_2", "delta_freq_3",
    "delta_phase_1", "delta_phase_2", "delta_phase_3",
    "dx0_w", "dx0_q", "dx0_theta", "dx0_z",
)  # fmt: skip


@dataclass(frozen=True)
class DrawLaw:
    """The distribution of a campaign's runs (see the module docstring).

    Attributes
    ----------
    spread : float
        Relative half-width of the coefficient factors, ``0 < spread <= 0.9``.
    """

    spread: float = 0.2

    def __post_init__(self) -> None:
        s = self.spread
        if isinstance(s, bool) or not isinstance(s, int | float) or not 0 < s <= 0.9:
            raise ValueError(f"spread must be in (0, 0.9], got {s!r}")
        object.__setattr__(self, "spread", float(s))

    def bounds(self) -> dict[str, tuple[float, float]]:
        """Lower and upper bound of each column of :data:`DRAW_NAMES` (factors, signal
        values and initial-state offsets) [-, -, rad, rad/s, rad, m/s, rad/s, rad, m]."""
        out = {f"k_{f}": (1 - self.spread, 1 + self.spread) for f in DRAWN_FIELDS}
        out["omega_amplitude"] = AMPLITUDE_RANGE
        out["omega_phase"] = (0.0, 2 * math.pi)
        for i in (1, 2, 3):
            out[f"delta_freq_{i}"] = DELTA_FREQ_RANGE
        for i in (1, 2, 3):
            out[f"delta_phase_{i}"] = (0.0, 2 * math.pi)
        for name, b in zip(("w", "q", "theta", "z"), X0_BOX, strict=True):
            out[f"dx0_{name}"] = (-b, b)
        return out

    def draw(self, rng: np.random.Generator) -> np.ndarray:
        """One run's values, in the order of :data:`DRAW_NAMES` (uniform on the bounds)."""
        lo, hi = np.array(list(self.bounds().values())).T
        return rng.uniform(lo, hi)


def run_seeds(seed: int, n: int) -> np.ndarray:
    """The per-run seeds of a campaign: ``SeedSequence(seed).spawn(n)``, one uint64 each."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed must be a whole number >= 0, got {seed!r}")
    children = np.random.SeedSequence(int(seed)).spawn(int(n))
    return np.array([c.generate_state(1, np.uint64)[0] for c in children], dtype=np.uint64)


@dataclass(frozen=True)
class CampaignDraws:
    """The drawn values of a campaign.

    Attributes
    ----------
    seeds : numpy.ndarray, shape (n,), uint64
        Per-run seeds (:func:`run_seeds`).
    values : numpy.ndarray, shape (n, len(DRAW_NAMES))
        Row ``i``: run ``i``'s draws, columns :data:`DRAW_NAMES`.
    law : DrawLaw
    """

    seeds: np.ndarray
    values: np.ndarray
    law: DrawLaw

    def row(self, i: int) -> dict[str, float]:
        """Run ``i``'s values by name."""
        return dict(zip(DRAW_NAMES, (float(v) for v in self.values[i]), strict=True))


def draw_campaign(n: int, seed: int, law: DrawLaw) -> CampaignDraws:
    """Draw ``n`` runs with ``seed`` (identical for the same arguments, bit for bit).

    Raises
    ------
    ValueError
        ``n <= 0`` or a bad seed.
    """
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n <= 0:
        raise ValueError(f"runs must be a whole number > 0, got {n!r}")
    seeds = run_seeds(seed, n)
    values = np.array([law.draw(np.random.default_rng(int(s))) for s in seeds])
    return CampaignDraws(seeds=seeds, values=values, law=law)


def drawn_scenario(base: Scenario, values: Mapping[str, float]) -> Scenario:
    """The base scenario with one run's values (a row of :class:`CampaignDraws`).

    The plant vehicle gets the drawn coefficients; the controller keeps the base
    scenario's controller vehicle.

    Raises
    ------
    ValueError
        If the drawn vehicle is not valid (e.g. its mass matrix is not positive definite).
    """
    v = base.vehicle
    changes = {f: getattr(v, f) * values[f"k_{f}"] for f in DRAWN_FIELDS}
    factor = values["k_mass"]
    changes["weight"] = v.weight * factor
    changes["buoyancy"] = v.buoyancy * factor
    vehicle = dataclasses.replace(v, **changes)
    x0 = tuple(
        float(a) + values[f"dx0_{k}"]
        for a, k in zip(base.x0, ("w", "q", "theta", "z"), strict=True)
    )
    dist, unc = base.disturbance, base.uncertainty
    if dist is not None:
        dist = dataclasses.replace(
            dist, amplitude=values["omega_amplitude"], phase=values["omega_phase"]
        )
    if unc is not None:
        unc = dataclasses.replace(
            unc,
            frequencies=tuple(values[f"delta_freq_{i}"] for i in (1, 2, 3)),
            phases=tuple(values[f"delta_phase_{i}"] for i in (1, 2, 3)),
        )
    return dataclasses.replace(
        base,
        vehicle=vehicle,
        design_vehicle=base.controller_vehicle,
        x0=x0,
        disturbance=dist,
        uncertainty=unc,
    )


#: Renamed for one word per concept; the old names warn for one release.
__getattr__ = deprecated_getattr(
    __name__,
    {
        "SAMPLED_FIELDS": ("auvcas.campaign.draws", "DRAWN_FIELDS"),
        "SAMPLE_NAMES": ("auvcas.campaign.draws", "DRAW_NAMES"),
        "CampaignSamples": ("auvcas.campaign.draws", "CampaignDraws"),
        "SamplingLaw": ("auvcas.campaign.draws", "DrawLaw"),
        "sample_campaign": ("auvcas.campaign.draws", "draw_campaign"),
        "sampled_scenario": ("auvcas.campaign.draws", "drawn_scenario"),
    },
)
