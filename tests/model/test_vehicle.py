"""Vehicle dataclass: validation and the normalised paper preset (paper-reading)."""

from __future__ import annotations

import dataclasses
import math

import pytest

import auvcas


def test_paper_vehicle_is_normalised_and_frozen(vehicle):
    # paper-reading: effective mass and inertia are 1 for the normalised preset.
    assert vehicle.heave_mass == 1.0
    assert vehicle.pitch_inertia == 1.0
    assert vehicle.stern_limit == pytest.approx(math.radians(25.0), rel=1e-15)
    with pytest.raises(dataclasses.FrozenInstanceError):
        vehicle.mass = 2.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("field", "value", "fragment"),
    [
        ("mass", -1.0, "Vehicle.mass must be > 0"),
        ("inertia_y", 0.0, "Vehicle.inertia_y must be > 0"),
        ("stern_limit", 0.0, "Vehicle.stern_limit must be > 0"),
        ("Z_uw", float("nan"), "Vehicle.Z_uw must be finite"),
        ("M_uq", float("inf"), "Vehicle.M_uq must be finite"),
        ("Z_wdot", 1.0, "mass - Vehicle.Z_wdot must be > 0"),
        ("M_qdot", 2.0, "inertia_y - Vehicle.M_qdot must be > 0"),
        ("z_B", "abc", "Vehicle.z_B must be a number"),
    ],
)
def test_invalid_vehicle_raises_value_error_naming_field(vehicle, field, value, fragment):
    with pytest.raises(ValueError, match=fragment.replace(".", r"\.")):
        dataclasses.replace(vehicle, **{field: value})


def test_model_rejects_non_vehicle():
    with pytest.raises(ValueError, match="vehicle must be an auvcas.Vehicle"):
        auvcas.DivingPlaneModel({"mass": 1.0})  # type: ignore[arg-type]
