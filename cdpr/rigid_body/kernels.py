"""The split plant's kernels (``kernels.c``) with the signatures and return values of the plain-float
functions of :mod:`cdpr.rigid_body.split` they replace: :func:`cable_state`, :func:`force_rates` and
:func:`plant_step`, or None where :func:`cdpr.native.library` is None.

Each :class:`cdpr.rigid_body.split.SplitPlant` is packed the first time a kernel sees it, every array
laid out by :mod:`cdpr.rigid_body.layout`. The ``detail`` of :func:`cable_state` is the kernel's cable
state, for these kernels only. Where the plain-float code raises (a cable on its pulley, behind its
run, wound in whole), the kernel says so and :func:`cdpr.native.raise_as_plain` answers.

:func:`cdpr.rigid_body.split.carriage_step` has no kernel: six products and sums take 0.3 us in
Python, less than a bare call through ctypes (0.4 us) before its arguments are packed.
"""
import ctypes
from collections.abc import Callable, Sequence

from cdpr.native import library, raise_as_plain
from cdpr.native.layout import offsets, size
from cdpr.native.packing import Doubles, PackedCache, function
from cdpr.rigid_body import layout, split
from cdpr.rigid_body.layout import CABLE_STATE, CABLE_STATE_INPUTS, DETAIL, FORCE_RATE_INPUTS, PLANT, STATE, STEP_INPUTS
from cdpr.rigid_body.split import SplitPlant


class _Plant:
    """A plant as ``kernels.c`` takes it, with the arrays typed for its sizes."""

    def __init__(self, plant: SplitPlant, lib: ctypes.CDLL) -> None:
        n, n_c = len(plant.cables), plant.n_carriages
        values: list[float] = [n, n_c, plant.mass, plant.inertia, plant.gravity_x, plant.gravity_y, plant.pulley_radius,
                  plant.drum_radius, plant.axial_stiffness, plant.axial_damping]
        for cable in plant.cables:
            values.extend(cable)
        self.array = Doubles(size(PLANT, n=n)).of(*values)
        self.state = ctypes.c_double * size(STATE, n=n)
        self.detail = ctypes.c_double * size(CABLE_STATE, n=n, n_c=n_c)
        cable_state, detail = offsets(CABLE_STATE, n=n, n_c=n_c), offsets(DETAIL)
        cables = cable_state["cables"]
        self.tensions = slice(cables + detail["tension"], None, detail["SIZE"])
        self.lengths = slice(cables + detail["length"], None, detail["SIZE"])
        self.forces = slice(cable_state["forces"], cables)
        self.rates = ctypes.c_double * n_c
        self.cable_inputs = Doubles(size(CABLE_STATE_INPUTS, n=n, n_c=n_c))
        self.rate_inputs = Doubles(size(FORCE_RATE_INPUTS, n=n, n_c=n_c))
        self.step_inputs = Doubles(size(STEP_INPUTS, n=n, n_c=n_c))
        self.cable_state = function(lib, "cdpr_split_cable_state", ctypes.c_int)
        self.force_rates = function(lib, "cdpr_split_force_rates", None)
        self.step = function(lib, "cdpr_split_plant_step", ctypes.c_int)     # a cable state, or None (NULL)


CDoubles = ctypes.Array[ctypes.c_double]     # the kernels' cable state, their detail


def kernels(lib: ctypes.CDLL) -> tuple[Callable[..., tuple[list[float], list[float], list[float], CDoubles]],
                                       Callable[..., list[float]], Callable[..., tuple[float, ...]]]:
    """``cable_state, force_rates, plant_step`` on ``lib``, a loaded kernel library."""
    packed: PackedCache[SplitPlant, _Plant] = PackedCache(lambda plant: _Plant(plant, lib))

    def cable_state(state: Sequence[float], carriages: Sequence[float], plant: SplitPlant, lag: float = 0.0
                    ) -> tuple[list[float], list[float], list[float], CDoubles]:
        """:func:`cdpr.rigid_body.split.cable_state`, native; ``detail`` is for this module's kernels."""
        p = packed(plant)
        detail = p.detail()
        if p.cable_state(p.array, p.cable_inputs.of(lag, *state, *carriages), detail) == layout.DOMAIN_ERROR:
            raise_as_plain(split.cable_state, state, carriages, plant, lag)
        return detail[p.tensions], detail[p.lengths], detail[p.forces], detail

    def force_rates(detail: CDoubles, state: Sequence[float], tau: Sequence[float], carriages: Sequence[float],
                    plant: SplitPlant) -> list[float]:
        """:func:`cdpr.rigid_body.split.force_rates`, native, of this module's :func:`cable_state` detail."""
        p = packed(plant)
        rates = p.rates()
        p.force_rates(p.array, detail, p.rate_inputs.of(*state, *tau, *carriages), rates)
        return rates[:]

    def plant_step(state: Sequence[float], tau: Sequence[float], carriages: Sequence[float], h: float,
                   plant: SplitPlant, detail: CDoubles | None = None, lag: float = 0.0) -> tuple[float, ...]:
        """:func:`cdpr.rigid_body.split.plant_step`, native; ``detail`` from this module's :func:`cable_state`."""
        p = packed(plant)
        out = p.state()
        if p.step(p.array, p.step_inputs.of(h, lag, *state, *tau, *carriages), detail, out) == layout.DOMAIN_ERROR:
            raise_as_plain(split.plant_step, state, tau, carriages, h, plant, None, lag)
        return tuple(out[:])

    return cable_state, force_rates, plant_step


_lib = library()
cable_state, force_rates, plant_step = (None,) * 3 if _lib is None else kernels(_lib)
