"""Native kernels of :func:`cdpr.trajectory_generation.reference` and
:func:`~cdpr.trajectory_generation.accelerations` (``trajectory.c``), with their signatures and return
values, or None where :func:`cdpr.native.library` is None.

Each :class:`cdpr.trajectory_generation.Plan` is packed the first time the kernel sees it.
"""
import ctypes

from cdpr import trajectory_generation
from cdpr.native import library
from cdpr.native.packing import Doubles, PackedCache, function


class _Plan:
    """A plan as ``trajectory.c`` takes it, with the kernel typed for its sizes."""

    def __init__(self, plan, lib):
        segments = plan.segments
        values = [len(segments), plan.intervals, plan.n_carriages, plan.n_cables,
                  *(s.start for s in segments), *(s.duration for s in segments)]
        for field in ("pose", "delta_pose"):
            for segment in segments:
                values.extend(getattr(segment, field))
        for segment in segments:
            for interval in segment.coefficients:
                for quantity in interval:
                    values.extend(quantity)
        array = Doubles(len(values))
        self.array = array.of(*values)
        n_c, n = plan.n_carriages, plan.n_cables
        self.out = ctypes.c_double * (6 + n_c + 3 * n)
        self.ends = 6 + n_c, 6 + n_c + n, 6 + n_c + 2 * n
        self.reference = function(lib, "cdpr_reference", ctypes.c_int)
        self.accelerations_out = ctypes.c_double * (3 + n)
        self.accelerations = function(lib, "cdpr_accelerations", ctypes.c_int)


def kernels(lib):
    """``reference, accelerations`` on ``lib``, a loaded kernel library."""
    packed = PackedCache(lambda plan: _Plan(plan, lib))

    def reference(plan, t):
        """:func:`cdpr.trajectory_generation.reference`, native."""
        p = packed(plan)
        out = p.out()
        if p.reference(p.array, ctypes.c_double(t), out):
            return trajectory_generation.reference(plan, t)
        carriages, tensions, alpha = p.ends
        return out[0:3], out[3:6], out[6:carriages], out[carriages:tensions], out[tensions:alpha], out[alpha:]

    def accelerations(plan, t):
        """:func:`cdpr.trajectory_generation.accelerations`, native."""
        p = packed(plan)
        out = p.accelerations_out()
        if p.accelerations(p.array, ctypes.c_double(t), out):
            return trajectory_generation.accelerations(plan, t)
        return out[0:3], out[3:]

    return reference, accelerations


_lib = library()
reference, accelerations = (None, None) if _lib is None else kernels(_lib)
