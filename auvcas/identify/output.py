"""The identified vehicle as a TOML vehicle file, and ``identification.json`` beside it.

The vehicle file names its start with ``base = "<preset>"`` when the start is a preset
(:data:`auvcas.model.presets.PRESETS`) and then gives only the identified fields, each with
its standard error and start value as a comment; a start read from a file is written out
in full (every field), the identified ones commented the same way.  Either loads with
:func:`auvcas.model.vehicle_file.load_vehicle` into :meth:`Identification.vehicle`.
"""

from __future__ import annotations

import json
from pathlib import Path

from auvcas.core import _io
from auvcas.identify.identification import Identification
from auvcas.model.presets import PRESETS
from auvcas.model.vehicle_file import FIELD_DOCS, dumps_vehicle

__all__ = ["dumps_identified_vehicle", "write_identification"]


def _note(fit: Identification, name: str) -> str:
    est, se = fit.estimates[name], fit.standard_errors[name]
    unit = FIELD_DOCS[name][0]
    rel = f" ({100 * se / abs(est):.2g} %)" if est != 0 else ""
    flag = "" if fit.identifiable[name] else "; NOT identifiable from these logs"
    return f"identified: standard error {se:.3g} {unit}{rel}; start {fit.start[name]:.6g}{flag}"


def dumps_identified_vehicle(fit: Identification, name: str | None = None) -> str:
    """TOML text of the identified vehicle; loads back to ``fit.vehicle(name)``."""
    v = fit.vehicle(name)
    base = fit.base
    head = [
        "# auvcas vehicle file written by 'auvcas identify' (SI units; angles in rad).",
        f"# Start: {base.name}; logs: {', '.join(fit.logs)}.",
        f"# IPOPT status {fit.status} after {fit.iterations} iterations; reduced chi^2 "
        f"{fit.reduced_chi2:.3g}. Estimates, covariance: identification.json.",
    ]
    if fit.unidentifiable:
        head.append(
            f"# {len(fit.unidentifiable)} direction(s) of the coefficients are not identifiable "
            "from these logs (see identification.json)."
        )
    if base.name in PRESETS and PRESETS[base.name]() == base:
        lines = ["[vehicle]", f'base = "{base.name}"', f"name = {json.dumps(v.name)}"]
        lines.append(f"source = {json.dumps(v.source)}")
        for n in fit.free:
            lines.append(f"{n} = {getattr(v, n)!r}  # {_note(fit, n)}")
        return "\n".join(head + [""] + lines) + "\n"
    comments = {n: _note(fit, n) for n in fit.free}
    return "\n".join(head + [""]) + "\n" + dumps_vehicle(v, comments=comments)


def write_identification(
    fit: Identification, out: str | Path, *, name: str | None = None, extra: dict | None = None
) -> tuple[Path, Path]:
    """Write the vehicle file ``out`` and ``identification.json`` in its folder (each atomically).

    Parameters
    ----------
    fit : Identification
    out : path
        The ``.toml`` vehicle file to write.
    name : str, optional
        ``name`` of the identified vehicle (default ``"<base>-identified"``).
    extra : dict, optional
        More keys for the JSON (e.g. validation).

    Returns
    -------
    (Path, Path)
        The vehicle file and the JSON file.
    """
    out = Path(out)
    text = dumps_identified_vehicle(fit, name)
    info = fit.to_dict()
    info["vehicle_file"] = out.name
    info["vehicle"] = fit.vehicle(name).name
    info.update(extra or {})
    json_path = out.parent / "identification.json"
    _io.atomic_write_text(json_path, _io.dumps(info) + "\n")
    _io.atomic_write_text(out, text)
    return out, json_path
