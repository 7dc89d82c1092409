"""Native kernels of :mod:`cdpr.carriage_split` (``carriage.c``): :func:`cable_state`,
:func:`force_rates` and :func:`plant_step`, with the signatures and return values of the plain-float
functions, or None where :func:`cdpr.native.library` is None.

Each :class:`cdpr.carriage_split.SplitPlant` is packed the first time a kernel sees it. The
``detail`` of :func:`cable_state` is the kernel's cable state, for these kernels only. Where the
plain-float code raises (a cable on its pulley, behind its run, wound in whole), the kernel says so
and that code runs, raising the same exception with its message.

:func:`cdpr.carriage_split.carriage_step` has no kernel: six products and sums take 0.3 us in
Python, less than a bare call through ctypes (0.4 us) before its arguments are packed.
"""
import ctypes

from cdpr import carriage_split
from cdpr.native import library
from cdpr.native.packing import Doubles, PackedCache, function

DETAIL = 13                             # doubles of the cable state per cable (carriage.c)


class _Plant:
    """A plant as ``carriage.c`` takes it, with the kernels typed for its sizes."""

    def __init__(self, plant, lib):
        n, n_c = len(plant.cables), plant.n_carriages
        values = [n, n_c, plant.mass, plant.inertia, plant.gravity_x, plant.gravity_y, plant.pulley_radius,
                  plant.drum_radius, plant.axial_stiffness, plant.axial_damping]
        for cable in plant.cables:
            values.extend(cable)
        array = Doubles(len(values))
        self.array = array.of(*values)
        self.n_c = n_c
        state, carriages = 6 + 2 * n, 3 * n_c
        self.state = ctypes.c_double * state
        self.detail = ctypes.c_double * (3 + n_c + DETAIL * n)
        self.rates = ctypes.c_double * n_c
        self.cable_inputs = Doubles(1 + state + carriages)
        self.rate_inputs = Doubles(state + n + carriages)
        self.step_inputs = Doubles(2 + state + n + carriages)
        self.cable_state = function(lib, "cdpr_cable_state", ctypes.c_int)
        self.force_rates = function(lib, "cdpr_force_rates", None)
        self.step = function(lib, "cdpr_plant_step", ctypes.c_int)     # a cable state, or None (NULL)


def kernels(lib):
    """``cable_state, force_rates, plant_step`` on ``lib``, a loaded kernel library."""
    packed = PackedCache(lambda plant: _Plant(plant, lib))

    def cable_state(state, carriages, plant, lag=0.0):
        """:func:`cdpr.carriage_split.cable_state`, native; ``detail`` is for this module's kernels."""
        p = packed(plant)
        detail = p.detail()
        if p.cable_state(p.array, p.cable_inputs.of(lag, *state, *carriages), detail):
            return carriage_split.cable_state(state, carriages, plant, lag)
        n_c = p.n_c
        details = 3 + n_c
        return detail[details::DETAIL], detail[details + 12::DETAIL], detail[3:details], detail

    def force_rates(detail, state, tau, carriages, plant):
        """:func:`cdpr.carriage_split.force_rates`, native, of this module's :func:`cable_state` detail."""
        p = packed(plant)
        rates = p.rates()
        p.force_rates(p.array, detail, p.rate_inputs.of(*state, *tau, *carriages), rates)
        return rates[:]

    def plant_step(state, tau, carriages, h, plant, detail=None, lag=0.0):
        """:func:`cdpr.carriage_split.plant_step`, native; ``detail`` from this module's :func:`cable_state`."""
        p = packed(plant)
        out = p.state()
        if p.step(p.array, p.step_inputs.of(h, lag, *state, *tau, *carriages), detail, out):
            return carriage_split.plant_step(state, tau, carriages, h, plant, None, lag)
        return tuple(out[:])

    return cable_state, force_rates, plant_step


_lib = library()
cable_state, force_rates, plant_step = (None,) * 3 if _lib is None else kernels(_lib)
