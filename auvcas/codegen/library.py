"""The shared shape of the ctypes wrappers of the compiled libraries.

The mission (:mod:`auvcas.codegen.mission_lib`), batch (:mod:`auvcas.codegen.batch_lib`)
and plant-period (:mod:`auvcas.codegen.period_lib`) libraries are loaded the same way:
:func:`auvcas.codegen.compiler.load_library` verifies the library in the private cache and
loads it by its absolute path, the entry point gets its ctypes signature, the sizes the
library was generated for are read from its ``long long f(void)`` size functions, inputs
are checked against them and handed over as C-contiguous float64 buffers, and a status
other than the entry point's success codes becomes a :class:`~auvcas.core.errors.CodegenError`.
:class:`CompiledLibrary` does these once; each wrapper names its entry point, signature
and sizes and adds its ``run``.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Self

import numpy as np

from auvcas.codegen import compiler as codegen
from auvcas.core.errors import CodegenError

__all__ = ["DOUBLE_P", "LONG_P", "CompiledLibrary", "read_sizes"]

#: ctypes pointer types of the float64 and int64 buffers.
DOUBLE_P = ctypes.POINTER(ctypes.c_double)
LONG_P = ctypes.POINTER(ctypes.c_longlong)


def read_sizes(lib: ctypes.CDLL, symbols: dict[str, str]) -> dict[str, int]:
    """``{field: value}`` of the ``long long f(void)`` size functions ``symbols[field]``."""
    out = {}
    for field, name in symbols.items():
        fn = getattr(lib, name)
        fn.restype = ctypes.c_longlong
        out[field] = int(fn())
    return out


@dataclass(frozen=True, kw_only=True)
class CompiledLibrary:
    """A loaded library of the cache and its entry point (base of the three wrappers).

    Attributes
    ----------
    path : pathlib.Path
        The shared library in the cache (absolute).

    Subclasses set :attr:`ENTRY`, :attr:`ARGTYPES`, :attr:`SIZES` (their dataclass fields
    of the sizes, read from the library), :attr:`OK` and :attr:`WHAT`.
    """

    #: Name of the C entry point (returns an ``int`` status).
    ENTRY: ClassVar[str]
    #: ctypes argument types of the entry point.
    ARGTYPES: ClassVar[tuple[Any, ...]]
    #: ``{size field: size function}`` of the library.
    SIZES: ClassVar[dict[str, str]]
    #: Status codes of the entry point that are not failures (0: done; 3: diverged).
    OK: ClassVar[tuple[int, ...]] = (0,)
    #: What the entry point runs, for the failure message.
    WHAT: ClassVar[str]

    path: Path
    _lib: ctypes.CDLL

    @classmethod
    def load(cls, path: Path) -> Self:
        """Verify and load the library at ``path`` (:func:`~auvcas.codegen.compiler.load_library`).

        Raises
        ------
        auvcas.CodegenError
            The library fails the cache checks, cannot be loaded or lacks a symbol.
        """
        lib = codegen.load_library(path)
        try:
            entry = getattr(lib, cls.ENTRY)
            entry.restype = ctypes.c_int
            entry.argtypes = list(cls.ARGTYPES)
            sizes = read_sizes(lib, cls.SIZES)
        except AttributeError as exc:
            raise CodegenError(f"{path}: not a library of {cls.WHAT} ({exc})") from None
        cls._check(lib, path)
        return cls(path=Path(path).resolve(), _lib=lib, **sizes)

    @classmethod
    def _check(cls, lib: ctypes.CDLL, path: Path) -> None:
        """Further checks of a freshly loaded library (none by default)."""

    def _call(self, *args: Any) -> int:
        """Call the entry point; return its status, CodegenError unless it is in :attr:`OK`."""
        rc = getattr(self._lib, self.ENTRY)(*args)
        if rc not in self.OK:
            raise CodegenError(f"{self.WHAT} failed with status {rc}")
        return rc

    @staticmethod
    def _input(name: str, a: Any, shape: tuple[int, ...], dtype: Any = float) -> np.ndarray:
        """``a`` as a C-contiguous array of ``dtype``; ValueError unless of ``shape``."""
        out = np.ascontiguousarray(a, dtype=dtype)
        if out.shape != shape:
            raise ValueError(f"{name} has shape {out.shape}, the library expects {shape}")
        return out

    @staticmethod
    def _ptr(a: np.ndarray) -> Any:
        """The ctypes pointer of a float64 or int64 buffer."""
        return a.ctypes.data_as(LONG_P if a.dtype == np.int64 else DOUBLE_P)
