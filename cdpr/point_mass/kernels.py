"""The point-mass kernels (``kernels.c``) with the signatures of the plain-float code they replace:
:func:`step_state` and :func:`cable_outputs` of :mod:`cdpr.point_mass.model`, :func:`distributed_torques`
of :mod:`cdpr.point_mass.control`, :func:`circle_references` of :mod:`cdpr.point_mass.references`; each is
None without the kernel library.

A model's parameters are packed into C arrays at its first call, beside the arrays its calls fill
in, every array laid out by :mod:`cdpr.point_mass.layout`: calls with one model object must not run at
the same time in two threads (each FMU instance builds its own model). A state the kernel finds out of
the domain is answered by :func:`cdpr.native.raise_as_plain`. Inputs go in by one ``struct.pack_into``
and outputs come out by one ``struct.unpack_from``: assigning or taking a slice of a ctypes array
converts each value on its own, about twice as slow.
"""
import ctypes
from collections.abc import Sequence
from functools import cache

from cdpr.native import library, raise_as_plain
from cdpr.native.layout import offsets, size
from cdpr.native.packing import Doubles, function
from cdpr.point_mass import control, references
from cdpr.point_mass import model as dynamics
from cdpr.point_mass.layout import (
    CABLE_INPUTS,
    CABLE_OUTPUTS,
    CIRCLE_INPUTS,
    CIRCLE_OUTPUTS,
    DOMAIN_ERROR,
    MODEL,
    STEP_INPUTS,
    TORQUE_INPUTS,
    TORQUE_OUTPUTS,
)
from cdpr.point_mass.model import PointMassModel
from cdpr.tension_distribution.layout import HINTED, SATURATED
from cdpr.tension_distribution.minimum_norm import active_sets

_MODELS_KEPT = 64                         # packed models kept before the cache starts afresh


class _Kernels:
    """The kernels for ``n`` cables and the array types they take (no argument types declared:
    :mod:`cdpr.native.packing`)."""

    def __init__(self, lib: ctypes.CDLL, n: int) -> None:
        self.model = ctypes.c_double * size(MODEL, n=n)
        self.step_inputs, self.state = Doubles(size(STEP_INPUTS, n=n)), Doubles(4)
        self.cable_inputs, self.cable_outputs = Doubles(size(CABLE_INPUTS, n=n)), Doubles(size(CABLE_OUTPUTS, n=n))
        self.torque_inputs = Doubles(size(TORQUE_INPUTS, n=n))
        self.torque_outputs, self.tau_at = Doubles(size(TORQUE_OUTPUTS, n=n)), offsets(TORQUE_OUTPUTS, n=n)["tau"]
        self.circle_inputs, self.circle_outputs = Doubles(size(CIRCLE_INPUTS, n=n)), Doubles(size(CIRCLE_OUTPUTS, n=n))
        self.pattern, sets = ctypes.c_byte * n, active_sets(n)
        self.n_sets, self.sets = len(sets), (ctypes.c_byte * (n * len(sets)))(*(s for p in sets for s in p))
        # PyDLL's functions keep the GIL over a call, shorter than releasing and taking it again
        self.step, self.cables, self.torques, self.circle_references = (
            function(lib, f"cdpr_point_mass_{name}", ctypes.c_int) for name in ("step", "cables", "torques",
                                                                                 "circle_references"))


@cache
def _kernels(n: int) -> _Kernels:
    lib = library()
    assert lib is not None, "the kernels are bound only where the library loaded"
    return _Kernels(lib, n)


class _Arrays:
    """The C arrays of one model's kernel calls."""

    def __init__(self, model: PointMassModel) -> None:
        n = len(model.anchors_x)
        if {len(model.anchors_y), len(model.inertia), len(model.damping)} != {n} or len(model.gravity) != 2:
            raise ValueError(f"point-mass model with {n} anchors x, {len(model.anchors_y)} anchors y, "
                             f"{len(model.inertia)} inertias, {len(model.damping)} dampings (one per cable) "
                             f"and gravity {model.gravity} (g_x, g_y)")
        k = self.kernels = _kernels(n)
        self.model = model                # held, so that its id stays this model's
        self.n = n
        self.parameters = k.model(model.mass, model.drum_radius, *model.anchors_x, *model.anchors_y,
                                  *model.inertia, *model.damping, *model.gravity)
        self.step_inputs, self.next = k.step_inputs.type(), k.state.type()
        self.cable_inputs, self.cable_outputs = k.cable_inputs.type(), k.cable_outputs.type()
        self.torque_inputs, self.torque_outputs = k.torque_inputs.type(), k.torque_outputs.type()
        self.circle_inputs, self.circle_outputs = k.circle_inputs.type(), k.circle_outputs.type()
        self.hint, self.active_set = k.pattern(), k.pattern()
        self.hinted: tuple[int, ...] | None = None    # the hint that self.hint holds


_arrays: dict[int, _Arrays] = {}          # id(model) -> its _Arrays


def _arrays_of(model: PointMassModel) -> _Arrays:
    arrays = _arrays.get(id(model))
    if arrays is None:
        if len(_arrays) >= _MODELS_KEPT:
            _arrays.clear()
        arrays = _arrays[id(model)] = _Arrays(model)
    return arrays


def _hint(a: _Arrays, hint: tuple[int, ...]) -> ctypes.Array[ctypes.c_byte]:
    """``a.hint`` holding ``hint``, copied only when it is another tuple than the last one: a
    distribution's next call mostly gets back the active set it returned."""
    if hint is not a.hinted:
        a.hint[:] = hint  # type: ignore[call-overload]  # ctypes takes any sequence; typeshed asks a list
        a.hinted = hint
    return a.hint


def _step_state(state: Sequence[float], tau: Sequence[float], h: float, model: PointMassModel) -> tuple[float, ...]:
    a = _arrays_of(model)
    k = a.kernels
    k.step_inputs.pack_into(a.step_inputs, 0, *state, *tau, h)
    if k.step(a.n, a.parameters, a.step_inputs, a.next) == DOMAIN_ERROR:
        raise_as_plain(dynamics.step_state, state, tau, h, model)
    return k.state.unpack_from(a.next)


def _cable_outputs(x: float, y: float, vx: float, vy: float, tau: Sequence[float], model: PointMassModel
                   ) -> tuple[float, ...]:
    a = _arrays_of(model)
    k, n = a.kernels, a.n
    k.cable_inputs.pack_into(a.cable_inputs, 0, x, y, vx, vy, *tau)
    if k.cables(n, a.parameters, a.cable_inputs, a.cable_outputs) == DOMAIN_ERROR:
        raise_as_plain(dynamics.cable_outputs, x, y, vx, vy, tau, model)
    return k.cable_outputs.unpack_from(a.cable_outputs)


def _distributed_torques(state: Sequence[float], reference: Sequence[float], kp: Sequence[float], kd: Sequence[float],
                         model: PointMassModel, lower: Sequence[float], upper: Sequence[float],
                         hint: tuple[int, ...] | None = None
                         ) -> tuple[tuple[float, ...], list[float], bool, tuple[int, ...]]:
    a = _arrays_of(model)
    k = a.kernels
    k.torque_inputs.pack_into(a.torque_inputs, 0, *state, *reference, *kp, *kd, *lower, *upper)
    found = k.torques(a.n, a.parameters, a.torque_inputs, k.n_sets, k.sets, None if hint is None else _hint(a, hint),
                      a.torque_outputs, a.active_set)
    if found == DOMAIN_ERROR:
        raise_as_plain(control.distributed_torques, state, reference, kp, kd, model, lower, upper, hint)
    outputs, at = k.torque_outputs.unpack_from(a.torque_outputs), k.tau_at
    held = hint if hint is not None and found & HINTED else tuple(a.active_set[:])
    return outputs[:at], list(outputs[at:]), bool(found & SATURATED), held


def _circle_references(t: float, circle: Sequence[float], model: PointMassModel, lower: Sequence[float],
                       upper: Sequence[float], hint: tuple[int, ...] | None = None
                       ) -> tuple[tuple[float, ...], bool, tuple[int, ...]]:
    a = _arrays_of(model)
    k, n = a.kernels, a.n
    k.circle_inputs.pack_into(a.circle_inputs, 0, t, *circle, *lower, *upper)
    found = k.circle_references(n, a.parameters, a.circle_inputs, k.n_sets, k.sets,
                                None if hint is None else _hint(a, hint), a.circle_outputs, a.active_set)
    if found == DOMAIN_ERROR:
        raise_as_plain(references.circle_references, t, circle, model, lower, upper, hint)
    return (k.circle_outputs.unpack_from(a.circle_outputs), bool(found & SATURATED),
            hint if hint is not None and found & HINTED else tuple(a.active_set[:]))


if library() is None:
    step_state = cable_outputs = distributed_torques = circle_references = None
else:
    step_state, cable_outputs, distributed_torques, circle_references = (
        _step_state, _cable_outputs, _distributed_torques, _circle_references)
