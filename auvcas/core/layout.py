"""Named layouts of the flat parameter vectors that cross into generated C.

Every vector a compiled closed loop takes at run time (vehicle coefficients, controller
context, controller gains, plant extras) is described once by a :class:`Layout`: an
ordered list of named fields, each a scalar, a vector, a row-major matrix or a nested
layout.  The same object packs numbers on the Python side (:meth:`Layout.pack`) and
slices a CasADi symbol on the graph side (:meth:`Layout.unpack`), so no offset is ever
counted by hand on either side of the C boundary.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Layout", "Unpacked"]

Shape = int | tuple[int, int]


class Unpacked(dict):
    """Named slices of a packed vector; fields are items and attributes (``u.K``, ``u["K"]``).

    ``u.vector`` is the whole packed (sub-)vector the slices were taken from.
    """

    vector: Any = None

    def __getattr__(self, name: str) -> Any:
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None


@dataclass(frozen=True)
class _Field:
    name: str
    shape: Shape | Layout

    @property
    def size(self) -> int:
        if isinstance(self.shape, Layout):
            return self.shape.size
        return self.shape if isinstance(self.shape, int) else math.prod(self.shape)


class Layout:
    """An ordered set of named fields packed into one flat float vector.

    Parameters
    ----------
    name : str
        Name of the vector (used in error messages and generated C comments).
    fields : sequence of (str, shape)
        Field name and shape: ``1`` a scalar, ``n`` a vector, ``(r, c)`` a matrix stored
        row-major, or another :class:`Layout` nested in place.

    Examples
    --------
    >>> lay = Layout("demo", [("U", 1), ("A", (2, 2)), ("K", 3)])
    >>> lay.size
    8
    >>> lay.pack(U=2.0, A=[[1, 2], [3, 4]], K=[5, 6, 7]).tolist()
    [2.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
    >>> float(lay.unpack(lay.pack(U=2.0, A=[[1, 2], [3, 4]], K=[5, 6, 7])).A[1, 0])
    3.0
    """

    def __init__(self, name: str, fields: list[tuple[str, Shape | Layout]]) -> None:
        self.name = name
        self._fields = tuple(_Field(n, s) for n, s in fields)
        names = [f.name for f in self._fields]
        if len(set(names)) != len(names):
            raise ValueError(f"layout {name!r} has duplicate field names: {names}")
        offsets, at = {}, 0
        for f in self._fields:
            offsets[f.name] = (at, at + f.size)
            at += f.size
        self._offsets = offsets
        self.size = at

    @property
    def names(self) -> tuple[str, ...]:
        """Field names in storage order."""
        return tuple(f.name for f in self._fields)

    def slice(self, name: str) -> slice:
        """Position of field ``name`` in the packed vector."""
        a, b = self._offsets[name]
        return slice(a, b)

    def __repr__(self) -> str:
        return f"Layout({self.name!r}, size={self.size}, fields={list(self.names)})"

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, Layout) and self.name == other.name and self._fields == other._fields
        )

    def __hash__(self) -> int:
        return hash((self.name, self._fields))

    def pack(self, values: Mapping[str, Any] | None = None, /, **kw: Any) -> np.ndarray:
        """Pack named values into a flat vector of length :attr:`size`.

        Every field must be given, with its exact size (a matrix as an ``(r, c)`` array or
        already flattened row-major; a nested layout as a mapping or a packed vector).

        Raises
        ------
        ValueError
            A field is missing, unknown, of the wrong size or not finite.
        """
        vals = dict(values or {}, **kw)
        unknown = sorted(set(vals) - set(self.names))
        if unknown:
            raise ValueError(f"{self.name}: unknown field(s) {unknown}; fields: {list(self.names)}")
        out = np.empty(self.size)
        for f in self._fields:
            if f.name not in vals:
                raise ValueError(f"{self.name}: missing field {f.name!r}")
            v = vals[f.name]
            if isinstance(f.shape, Layout) and isinstance(v, Mapping):
                v = f.shape.pack(v)
            arr = np.asarray(v, dtype=float).ravel()
            if arr.size != f.size:
                raise ValueError(f"{self.name}.{f.name} must have {f.size} entries, got {arr.size}")
            out[self.slice(f.name)] = arr
        if not np.isfinite(out).all():  # one check; the first bad field named
            for f in self._fields:
                arr = out[self.slice(f.name)]
                if not np.isfinite(arr).all():
                    raise ValueError(f"{self.name}.{f.name} must be finite, got {arr.tolist()}")
        return out

    def unpack(self, vec: Any) -> Unpacked:
        """Named views of a packed vector: CasADi SX/MX symbol or numpy array.

        Scalars come back as scalars, vectors as column vectors (CasADi) or 1-D arrays
        (numpy), matrices with their shape, nested layouts as nested :class:`Unpacked`.
        """
        ca = sys.modules.get("casadi")  # a CasADi value implies casadi is loaded
        symbolic = ca is not None and isinstance(vec, ca.SX | ca.MX | ca.DM)
        if not symbolic:
            vec = np.asarray(vec, dtype=float).ravel()
        n = vec.shape[0] if not symbolic else vec.size1()
        if n != self.size:
            raise ValueError(f"{self.name}: expected {self.size} entries, got {n}")
        out = Unpacked()
        out.vector = vec
        for f in self._fields:
            part = vec[self.slice(f.name)]
            if isinstance(f.shape, Layout):
                out[f.name] = f.shape.unpack(part)
            elif isinstance(f.shape, tuple):
                r, c = f.shape
                # row-major storage; CasADi reshapes column-major, hence the transpose
                out[f.name] = ca.reshape(part, c, r).T if symbolic else part.reshape(r, c)
            elif f.shape == 1:
                out[f.name] = part[0] if symbolic else float(part[0])
            else:
                out[f.name] = part
        return out
