"""The trajectory generator's kernels (``kernels.c``) with the signatures and return values of
:func:`cdpr.trajectory_generation.plan.reference` and :func:`~cdpr.trajectory_generation.plan.accelerations`,
or None where :func:`cdpr.native.library` is None.

Each :class:`cdpr.trajectory_generation.plan.Plan` is packed the first time the kernel sees it, laid out
by :mod:`cdpr.trajectory_generation.layout`. Where the plain-float code raises (a time that is NaN), the
kernel says so and :func:`cdpr.native.raise_as_plain` answers.
"""
import ctypes
from collections.abc import Callable

from cdpr.native import library, raise_as_plain
from cdpr.native.layout import offsets, size
from cdpr.native.packing import Doubles, PackedCache, function
from cdpr.trajectory_generation import layout
from cdpr.trajectory_generation import plan as plans
from cdpr.trajectory_generation.layout import ACCELERATIONS, REFERENCE
from cdpr.trajectory_generation.plan import Plan


class _Plan:
    """A plan as ``kernels.c`` takes it, with the output arrays typed for its sizes."""

    def __init__(self, plan: Plan, lib: ctypes.CDLL) -> None:
        segments = plan.segments
        values: list[float] = [len(segments), plan.intervals, plan.n_carriages, plan.n_cables,
                  *(s.start for s in segments), *(s.duration for s in segments)]
        for field in ("pose", "delta_pose"):
            for segment in segments:
                values.extend(getattr(segment, field))
        for segment in segments:
            for interval in segment.coefficients:
                for quantity in interval:
                    values.extend(quantity)
        self.array = Doubles(len(values)).of(*values)
        counts = {"n_c": plan.n_carriages, "n": plan.n_cables}
        self.out = ctypes.c_double * size(REFERENCE, **counts)
        at = offsets(REFERENCE, **counts)
        self.parts = [slice(a, b) for a, b in zip(
            (at["pose"], at["pose_rate"], at["carriages"], at["tensions"], at["alpha"], at["alpha_rate"]),
            (at["pose_rate"], at["carriages"], at["tensions"], at["alpha"], at["alpha_rate"], at["SIZE"]))]
        self.reference = function(lib, "cdpr_trajectory_reference", ctypes.c_int)
        self.accelerations_out = ctypes.c_double * size(ACCELERATIONS, **counts)
        self.alpha_accelerations = offsets(ACCELERATIONS, **counts)["alpha"]
        self.accelerations = function(lib, "cdpr_trajectory_accelerations", ctypes.c_int)


def kernels(lib: ctypes.CDLL) -> tuple[Callable[[Plan, float], plans.References],
                                       Callable[[Plan, float], tuple[list[float], list[float]]]]:
    """``reference, accelerations`` on ``lib``, a loaded kernel library."""
    packed: PackedCache[Plan, _Plan] = PackedCache(lambda plan: _Plan(plan, lib))

    def reference(plan: Plan, t: float) -> plans.References:
        """:func:`cdpr.trajectory_generation.plan.reference`, native."""
        p = packed(plan)
        out = p.out()
        if p.reference(p.array, ctypes.c_double(t), out) == layout.DOMAIN_ERROR:
            raise_as_plain(plans.reference, plan, t)
        pose, pose_rate, carriages, tensions, alpha, alpha_rate = p.parts
        return out[pose], out[pose_rate], out[carriages], out[tensions], out[alpha], out[alpha_rate]

    def accelerations(plan: Plan, t: float) -> tuple[list[float], list[float]]:
        """:func:`cdpr.trajectory_generation.plan.accelerations`, native."""
        p = packed(plan)
        out = p.accelerations_out()
        if p.accelerations(p.array, ctypes.c_double(t), out) == layout.DOMAIN_ERROR:
            raise_as_plain(plans.accelerations, plan, t)
        return out[:p.alpha_accelerations], out[p.alpha_accelerations:]

    return reference, accelerations


_lib = library()
reference, accelerations = (None, None) if _lib is None else kernels(_lib)
