"""The C twin of :func:`cdpr.tension_distribution.minimum_norm.tension_distribution` (``minimum_norm.c``)
with its signature, or None without the kernel library (:func:`cdpr.native.library`).

The point-mass kernels call the twin inside C; this binding calls it on its own, so that the tests hold
it to the plain-float code for every number of rows, and a C caller to come can rely on what they hold.
"""
import ctypes
from collections.abc import Callable, Sequence
from functools import cache

from cdpr.native import library, raise_as_plain
from cdpr.native.packing import Doubles, function
from cdpr.tension_distribution import minimum_norm
from cdpr.tension_distribution.layout import HINTED, MAX_ROWS, SATURATED


class _Arrays:
    """The C arrays of one size of problem (``rows`` x ``n``), and its active sets."""

    def __init__(self, rows: int, n: int) -> None:
        sets = minimum_norm.active_sets(n, rows)
        self.n_sets, self.sets = len(sets), (ctypes.c_byte * (n * len(sets)))(*(s for p in sets for s in p))
        self.structure, self.wrench, self.bounds = Doubles(rows * n), Doubles(rows), Doubles(n)
        self.forces, self.pattern = ctypes.c_double * n, ctypes.c_byte * n


def kernels(lib: ctypes.CDLL) -> Callable[..., tuple[list[float], bool, tuple[int, ...]]]:
    """``tension_distribution`` on ``lib``, a loaded kernel library."""
    distribute = function(lib, "cdpr_tension_distribution", ctypes.c_int)
    arrays = cache(_Arrays)

    def tension_distribution(structure: Sequence[Sequence[float]], wrench: Sequence[float], lo: Sequence[float],
                             hi: Sequence[float], hint: tuple[int, ...] | None = None
                             ) -> tuple[list[float], bool, tuple[int, ...]]:
        """:func:`cdpr.tension_distribution.minimum_norm.tension_distribution`, native."""
        rows, n = len(structure), len(lo)
        if not 1 <= rows <= MAX_ROWS:
            raise_as_plain(minimum_norm.tension_distribution, structure, wrench, lo, hi, hint)
        a = arrays(rows, n)
        forces, pattern = a.forces(), a.pattern()
        found = distribute(rows, n, a.structure.of(*(v for row in structure for v in row)), a.wrench.of(*wrench),
                           a.bounds.of(*lo), a.bounds.of(*hi), a.n_sets, a.sets,
                           None if hint is None else a.pattern(*hint), forces, pattern)
        return forces[:], bool(found & SATURATED), hint if hint is not None and found & HINTED else tuple(pattern[:])

    return tension_distribution


_lib = library()
tension_distribution = None if _lib is None else kernels(_lib)
