"""The paper's printed values (``data/paper_values.json``) and helpers to read them.

These numbers are the paper's *claims*, transcribed as printed; several are inconsistent
(docs/paper-reading.md) and :mod:`auvcas.studies.paper_audit` checks them.
"""

from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources
from typing import Any

import numpy as np

from auvcas.core._deprecate import renamed_keyword
from auvcas.core.names import ScenarioName

__all__ = ["load_paper_values", "paper_gain", "paper_plant_matrices"]


@lru_cache(maxsize=1)
def _load() -> str:
    return resources.files("auvcas.core").joinpath("data/paper_values.json").read_text("utf-8")


def load_paper_values() -> dict[str, Any]:
    """Return a fresh copy of the paper's printed numbers as a dict (see the JSON's ``_about``)."""
    return json.loads(_load())


def paper_plant_matrices() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Printed A (3x3), B (3x1), C (1x3) at U = 2 m/s (paper Section 5, 4 decimals)."""
    lin = load_paper_values()["linear_model_u2"]
    return (np.array(lin["A"], float), np.array(lin["B"], float), np.array(lin["C"], float))


@renamed_keyword("scenario", "case")
def paper_gain(case: ScenarioName | str) -> np.ndarray:
    """Printed gain K, shape (3,), of ``"nominal"``, ``"perturbed"`` or ``"uncertain"``."""
    cases = load_paper_values()["lmi_results"]
    if case not in cases:
        raise ValueError(f"scenario must be one of {sorted(cases)}, got {case!r}")
    return np.array(cases[case]["K"], float).reshape(3)
