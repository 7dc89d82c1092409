"""What the kernels' wrappers share: the packed form of each plant or plan, made once, and function
objects without declared argument types.

ctypes passes ctypes arrays, ints and ``c_double`` objects as they are when a function declares no
argument types, where declared ones cost ~50 ns per argument and call to check (a kernel call with
eight arguments 0.55 against 0.93 us); it fills an array from one ``struct.pack`` several times
faster than from Python floats (26 doubles 0.75 against 6 us; measured on the 2-core machine,
loaded). A kernel therefore takes its inputs in one array, which its wrapper makes of the exact
size the kernel reads: nothing checks it at the call.
"""
import ctypes
import struct
from _ctypes import CFuncPtr
from collections.abc import Callable
from typing import Generic, TypeVar

PACKED = 16                      # objects kept packed at once (one per component instance)


class Doubles:
    """An array type of ``count`` doubles, filled from floats with one copy: ``Doubles(3).of(1.0, 2.0, 3.0)``,
    or ``pack_into(array, 0, 1.0, 2.0, 3.0)`` into an array made once; ``unpack_from(array)``: its
    values as a tuple, in one copy too."""

    def __init__(self, count: int) -> None:
        self.type = ctypes.c_double * count
        self._struct = struct.Struct(f"{count}d")
        self.pack_into, self.unpack_from = self._struct.pack_into, self._struct.unpack_from

    def of(self, *values: float) -> ctypes.Array[ctypes.c_double]:
        return self.type.from_buffer_copy(self._struct.pack(*values))


def function(lib: ctypes.CDLL, name: str, restype: type[ctypes.c_int] | None) -> CFuncPtr:
    """A new function object for ``lib``'s ``name`` returning ``restype``, no argument types declared."""
    f = lib[name]
    f.restype = restype
    return f


_Obj = TypeVar("_Obj")
_Packed = TypeVar("_Packed")


class PackedCache(Generic[_Obj, _Packed]):
    """``pack(obj)`` of each object it is called with, made the first time (objects are immutable
    plain data, built once per initialization); the latest :data:`PACKED` are kept."""

    def __init__(self, pack: Callable[[_Obj], _Packed]) -> None:
        self._pack = pack
        self._entries: dict[int, tuple[_Obj, _Packed]] = {}  # id(obj) -> (obj, packed): holding obj keeps its id unique

    def __call__(self, obj: _Obj) -> _Packed:
        entry = self._entries.get(id(obj))
        if entry is None:
            if len(self._entries) >= PACKED:
                del self._entries[next(iter(self._entries))]
            entry = self._entries[id(obj)] = obj, self._pack(obj)
        return entry[1]
