"""What the kernels' wrappers share: the packed form of each plant or plan, made once, and function
objects whose argument types are exact array types.

ctypes converts an argument declared as an exact array type several times faster than one declared
``POINTER(c_double)``, and fills an array from one ``struct.pack`` several times faster than from
Python floats (measured on the 2-core machine, loaded: a call with four arrays 0.6 against 1.2 us,
26 doubles 0.75 against 6 us); a kernel therefore takes its inputs in one array, and each packed
plant or plan has its own function objects, typed for its sizes.
"""
import ctypes
import struct

PACKED = 16                      # objects kept packed at once (one per component instance)


class Doubles:
    """An array type of ``count`` doubles, filled from floats with one copy: ``Doubles(3).of(1.0, 2.0, 3.0)``,
    or ``pack_into(array, 0, 1.0, 2.0, 3.0)`` into an array made once; ``unpack_from(array)``: its
    values as a tuple, in one copy too."""

    def __init__(self, count):
        self.type = ctypes.c_double * count
        self._struct = struct.Struct(f"{count}d")
        self.pack_into, self.unpack_from = self._struct.pack_into, self._struct.unpack_from

    def of(self, *values):
        return self.type.from_buffer_copy(self._struct.pack(*values))


def function(lib, name, restype, *argtypes):
    """A new function object for ``lib``'s ``name`` with its own ``argtypes`` and ``restype``."""
    f = lib[name]
    f.argtypes, f.restype = argtypes, restype
    return f


class PackedCache:
    """``pack(obj)`` of each object it is called with, made the first time (objects are immutable
    plain data, built once per initialization); the latest :data:`PACKED` are kept."""

    def __init__(self, pack):
        self._pack = pack
        self._entries = {}                 # id(obj) -> (obj, packed): holding obj keeps its id unique

    def __call__(self, obj):
        entry = self._entries.get(id(obj))
        if entry is None:
            if len(self._entries) >= PACKED:
                del self._entries[next(iter(self._entries))]
            entry = self._entries[id(obj)] = obj, self._pack(obj)
        return entry[1]
