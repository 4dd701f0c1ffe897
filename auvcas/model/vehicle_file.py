"""TOML vehicle files: a ``[vehicle]`` table of :class:`~auvcas.model.vehicle.Vehicle` fields in SI.

A file either gives every physical field, or names a preset with ``base = "remus100"``
(:data:`auvcas.model.presets.PRESETS`) and overrides some fields::

    [vehicle]
    base = "remus100"
    name = "remus100-heavy"
    weight = 306.0          # N: neutrally buoyant variant
    stern_limit = "15 deg"  # angles and speeds may carry a unit; bare numbers are SI

:func:`load_vehicle` / :func:`loads_vehicle` read one (stdlib :mod:`tomllib`); every
problem is one ``ValueError`` line naming the file, the field and what is wrong.
:func:`template` is an annotated file to start from (REMUS 100 values, units, sources).
"""

from __future__ import annotations

import dataclasses
import difflib
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from auvcas.core._toml_values import kind, number, one_line, parse, read_text, short
from auvcas.core.units import Dimension, parse_quantity
from auvcas.model.presets import GRAVITY, PRESETS, remus100
from auvcas.model.vehicle import Vehicle, vehicle_coefficients

__all__ = [
    "FIELD_DOCS",
    "dumps_vehicle",
    "get_vehicle",
    "load_vehicle",
    "loads_vehicle",
    "template",
    "vehicle_from_mapping",
]

#: Unit and meaning of every :class:`Vehicle` field, in the order files list them.
FIELD_DOCS: dict[str, tuple[str, str]] = {
    "name": ("-", "short name"),
    "source": ("-", "where the numbers come from"),
    "mass": ("kg", "mass m = W / g"),
    "inertia_y": ("kg m^2", "pitch moment of inertia I_y about the body origin"),
    "weight": ("N", "weight W"),
    "buoyancy": ("N", "buoyancy B"),
    "x_G": ("m", "centre of gravity, x forward of the body origin"),
    "z_G": ("m", "centre of gravity, z below the body origin"),
    "x_B": ("m", "centre of buoyancy, x"),
    "z_B": ("m", "centre of buoyancy, z"),
    "Z_wdot": ("kg", "heave added mass"),
    "Z_qdot": ("kg m", "heave added mass from pitch acceleration"),
    "M_wdot": ("kg m", "pitch added mass from heave acceleration"),
    "M_qdot": ("kg m^2/rad", "pitch added inertia"),
    "Z_uw": ("kg/m", "heave body and fin lift, per u w"),
    "Z_uq": ("kg/rad", "heave added-mass cross term and fin lift, per u q"),
    "M_uw": ("kg", "pitch body and fin lift and Munk moment, per u w"),
    "M_uq": ("kg m/rad", "pitch added-mass cross term and fin lift, per u q"),
    "Z_ww": ("kg/m", "heave cross-flow drag, per w|w|"),
    "Z_qq": ("kg m/rad^2", "heave cross-flow drag, per q|q|"),
    "M_ww": ("kg", "pitch cross-flow drag, per w|w|"),
    "M_qq": ("kg m^2/rad^2", "pitch cross-flow drag, per q|q|"),
    "Z_uuds": ("kg/(m rad)", "stern-plane lift, per u^2 delta"),
    "M_uuds": ("kg/rad", "stern-plane moment, per u^2 delta"),
    "stern_limit": ("rad", "stern-plane saturation |delta| <= stern_limit"),
    "speed_range": ("m/s", "surge speeds the coefficients are valid for [min, max]"),
    "nominal_speed": ("m/s", "design speed, inside speed_range"),
}

_TEXT = ("name", "source")
_POSITIVE = ("mass", "inertia_y", "weight", "buoyancy", "stern_limit", "nominal_speed")
#: Fields a file without ``base`` must give (all but the free text).
_REQUIRED = tuple(f for f in FIELD_DOCS if f not in _TEXT)


def _fields() -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(Vehicle))


#: Fields that accept a string with a unit (``stern_limit = "13.6 deg"``), by dimension.
_WITH_UNITS: dict[str, Dimension] = {
    "stern_limit": "angle",
    "speed_range": "speed",
    "nominal_speed": "speed",
}


def _quantity(where: str, key: str, value: Any) -> float:
    """A field's number in SI: a TOML number, or for :data:`_WITH_UNITS` a string such as
    ``"13.6 deg"`` or ``"3 kn"`` (:func:`auvcas.core.units.parse_quantity`)."""
    if isinstance(value, str) and key in _WITH_UNITS:
        try:
            return parse_quantity(value, _WITH_UNITS[key])
        except ValueError as exc:
            raise ValueError(f"{where}: {one_line(exc)}") from None
    return number(where, value)


def vehicle_from_mapping(data: Mapping[str, Any], *, filename: str = "<mapping>") -> Vehicle:
    """The vehicle of a parsed file (the whole document, with its ``vehicle`` table).

    Parameters
    ----------
    data : mapping
        ``{"vehicle": {...}}`` as :func:`tomllib.loads` returns it.
    filename : str
        Named in error messages.

    Raises
    ------
    ValueError
        One line ``"<file>: vehicle.<field>: <what is wrong>"``: unknown or missing field,
        wrong type, non-finite value, non-positive mass/inertia/weight/buoyancy/stern
        limit/nominal speed, unknown base, or a combination :class:`Vehicle` rejects.
    """
    if not isinstance(data, Mapping):
        raise ValueError(f"{filename}: expected a table with a [vehicle] section")
    extra = sorted(str(k) for k in data if k != "vehicle")
    if extra:
        raise ValueError(f"{filename}: unknown top-level key(s) {extra}; expected only [vehicle]")
    if "vehicle" not in data:
        raise ValueError(f"{filename}: missing the [vehicle] table")
    table = data["vehicle"]
    if not isinstance(table, Mapping):
        raise ValueError(f"{filename}: vehicle must be a table, got {kind(table)}")
    valid = _fields()
    values: dict[str, Any] = {}
    base = None
    for key, value in table.items():
        where = f"{filename}: vehicle.{key}"
        if key == "base":
            if not isinstance(value, str):
                raise ValueError(f"{where} must be a preset name (a string), got {kind(value)}")

            if value not in PRESETS:
                raise ValueError(
                    f"{where}: unknown preset {value!r}; presets: {', '.join(PRESETS)}"
                )
            base = PRESETS[value]()
            continue
        if key not in valid:
            near = difflib.get_close_matches(str(key), valid, n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise ValueError(f"{filename}: unknown field vehicle.{short(key)}{hint}")
        if key in _TEXT:
            if not isinstance(value, str):
                raise ValueError(f"{where} must be a string, got {kind(value)}")
            values[key] = value
        elif key == "speed_range":
            if not isinstance(value, list) or len(value) != 2:
                raise ValueError(f"{where} must be an array [min, max] of two speeds [m/s]")
            lo, hi = (_quantity(f"{where}[{i}]", key, v) for i, v in enumerate(value))
            if not 0 < lo < hi:
                raise ValueError(f"{where} must satisfy 0 < min < max, got [{lo!r}, {hi!r}]")
            values[key] = (lo, hi)
        else:
            values[key] = _quantity(where, key, value)
            if key in _POSITIVE and not values[key] > 0:
                unit = FIELD_DOCS[key][0]
                raise ValueError(f"{where} must be > 0 {unit}, got {values[key]!r}")
    if base is None:
        missing = [f for f in _REQUIRED if f not in values]
        if missing:
            raise ValueError(
                f"{filename}: missing field vehicle.{missing[0]} "
                f'({len(missing)} missing; give every field or base = "remus100")'
            )
    try:
        with np.errstate(all="ignore"):
            v = Vehicle(**values) if base is None else dataclasses.replace(base, **values)
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise ValueError(f"{filename}: {one_line(exc)}") from None
    try:
        with np.errstate(all="ignore"):
            finite = bool(np.all(np.isfinite(v.mass_matrix))) and bool(
                np.all(np.isfinite(vehicle_coefficients(v)))
            )
    except (ValueError, np.linalg.LinAlgError):
        finite = False
    if not finite:
        raise ValueError(
            f"{filename}: vehicle coefficients overflow (a product of fields such as "
            "m x_G or z_G W is not finite)"
        )
    return v


def loads_vehicle(text: str, *, filename: str = "<string>") -> Vehicle:
    """The vehicle of TOML ``text`` (see :func:`vehicle_from_mapping`).

    Raises
    ------
    ValueError
        One line; a TOML syntax error gives its line and column.
    """
    data = parse(text, filename)
    return vehicle_from_mapping(data, filename=filename)


def load_vehicle(path: str | Path) -> Vehicle:
    """The vehicle of the TOML file ``path``.

    Raises
    ------
    ValueError
        One line naming the file: not found, not UTF-8, or any error of
        :func:`loads_vehicle`.
    """
    return loads_vehicle(read_text(path, "vehicle"), filename=str(Path(path)))


def _toml_value(value: Any) -> str:
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string is a valid TOML basic string
    if isinstance(value, tuple | list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return repr(float(value))


def dumps_vehicle(v: Vehicle, *, comments: dict[str, str] | None = None) -> str:
    """A TOML vehicle file of ``v`` (every field, units as comments) that loads back to ``v``.

    Parameters
    ----------
    v : Vehicle
    comments : dict, optional
        Extra comment (e.g. the source of the value) per field.
    """
    comments = comments or {}
    lines = ["[vehicle]"]
    for name in FIELD_DOCS:
        unit, meaning = FIELD_DOCS[name]
        note = f"{meaning} [{unit}]" if unit != "-" else meaning
        if name in comments:
            note += f"; {comments[name]}"
        lines.append(f"{name} = {_toml_value(getattr(v, name))}  # {note}")
    return "\n".join(lines) + "\n"


def template() -> str:
    """An annotated vehicle file to start from: REMUS 100 (Prestero 2001), loads to ``remus100()``.

    Examples
    --------
    >>> from auvcas.model.presets import remus100
    >>> loads_vehicle(template()) == remus100()
    True
    """

    src = "Prestero (2001) ch. 4"
    notes = {f: src for f in _REQUIRED}
    notes.update(
        mass=f"W / g, g = {GRAVITY} m/s^2 (299 N / 9.81)",
        x_B="0: body origin at the centre of buoyancy",
        z_B="0: body origin at the centre of buoyancy",
        stern_limit=f"13.6 deg, {src}",
        speed_range="REMUS 100 operating speeds",
        nominal_speed="REMUS 100 cruise speed",
    )
    head = [
        "# auvcas vehicle file (TOML). Bare numbers are SI (angles in rad); stern_limit,",
        '# speed_range and nominal_speed may carry a unit: stern_limit = "13.6 deg",',
        '# nominal_speed = "3 kn" (units: rad, deg; m/s, kn, km/h). Every physical field is given',
        '# below; alternatively write base = "remus100" (or "paper") in [vehicle] and give',
        "# only the fields that differ. Equations: see auvcas.model.vehicle.Vehicle.",
        "# Values: REMUS 100, T. Prestero (2001), 'Verification of a six-degree of freedom",
        "# simulation model for the REMUS autonomous underwater vehicle', MIT/WHOI MS thesis,",
        "# ch. 4 tables. Load it with: auvcas simulate --vehicle FILE.toml ...",
        "",
    ]
    return "\n".join(head) + dumps_vehicle(remus100(), comments=notes)


def get_vehicle(name_or_path: str | Path) -> Vehicle:
    """A preset by name, or the vehicle of a TOML file (:func:`load_vehicle`).

    Parameters
    ----------
    name_or_path : str or path
        A key of :data:`PRESETS`, or the path of a ``.toml`` vehicle file.

    Raises
    ------
    ValueError
        One line: unknown preset (listing the valid ones), missing file, or a bad file.
    """
    if isinstance(name_or_path, str) and name_or_path.strip().lower() in PRESETS:
        return PRESETS[name_or_path.strip().lower()]()  # preset names are case-insensitive
    if not isinstance(name_or_path, str | Path):
        raise ValueError(f"vehicle must be a preset name or a .toml path, got {name_or_path!r}")
    path = Path(name_or_path)
    if path.suffix.lower() != ".toml":
        raise ValueError(
            f"unknown vehicle {str(name_or_path)!r}; presets: {', '.join(PRESETS)} (or a FILE.toml)"
        )
    return load_vehicle(path)
