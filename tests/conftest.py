"""Shared fixtures: the paper's printed values and the normalised paper vehicle."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def paper_values() -> dict:
    """The paper's printed numbers (package data: auvcas/core/data/paper_values.json)."""
    from auvcas.core.paper import load_paper_values

    return load_paper_values()


@pytest.fixture(scope="session")
def vehicle():
    import auvcas

    return auvcas.paper_vehicle()


@pytest.fixture(scope="session")
def model(vehicle):
    import auvcas

    return auvcas.DivingPlaneModel(vehicle)


@pytest.fixture(autouse=True, scope="session")
def _cache_dir(tmp_path_factory):
    """Keep generated-C caches of the test session out of the user's cache folder."""
    if "AUVCAS_CACHE" not in os.environ:
        os.environ["AUVCAS_CACHE"] = str(tmp_path_factory.mktemp("auvcas-cache"))
    yield
