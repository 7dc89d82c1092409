"""The point-mass kernels (``point_mass.c``) with the signatures of the plain-float code they
replace: :func:`step_state`, :func:`cable_tensions`, :func:`cable_kinematics` and
:func:`joint_references` of :mod:`cdpr.point_mass`, :func:`distributed_torques` of
:mod:`cdpr.control`; each is None without the kernel library.

A model's parameters are packed into C arrays at its first call, beside the arrays its calls fill
in: calls with one model object must not run at the same time in two threads (each FMU instance
builds its own model). A state the kernel finds out of the domain is handed to the plain-float
code, which raises the error with its message.
"""
import ctypes
from functools import lru_cache

from cdpr import control, point_mass
from cdpr.native import library
from cdpr.tension_distribution import active_sets

_MODELS_KEPT = 64                         # packed models kept before the cache starts afresh


class _Kernels:
    """The kernels for ``n`` cables, their arguments typed as the exact arrays passed: ctypes
    converts those fastest (a pointer type costs about 0.25 us per argument and call)."""

    def __init__(self, lib, n):
        self.model, self.step_inputs = ctypes.c_double * (4 + 4 * n), ctypes.c_double * (5 + n)
        self.tension_inputs, self.torque_inputs = ctypes.c_double * (4 + n), ctypes.c_double * (14 + 2 * n)
        self.state, self.tensions, self.torque_outputs = ctypes.c_double * 4, ctypes.c_double * n, ctypes.c_double * (2 + n)
        self.reference_inputs, self.reference_outputs = ctypes.c_double * (6 + 2 * n), ctypes.c_double * (4 * n)
        self.kinematics_outputs = ctypes.c_double * (3 * n)
        self.pattern, sets = ctypes.c_byte * n, active_sets(n)
        self.n_sets, self.sets = len(sets), (ctypes.c_byte * (n * len(sets)))(*(s for p in sets for s in p))
        # PYFUNCTYPE: the GIL is kept over a call, shorter than releasing and taking it again
        self.step = ctypes.PYFUNCTYPE(ctypes.c_int, ctypes.c_int, self.model, self.step_inputs, self.state)(
            ("cdpr_point_mass_step", lib))
        self.cable_tensions = ctypes.PYFUNCTYPE(ctypes.c_int, ctypes.c_int, self.model, self.tension_inputs,
                                                self.tensions)(("cdpr_point_mass_tensions", lib))
        self.torques = ctypes.PYFUNCTYPE(ctypes.c_int, ctypes.c_int, self.model, self.torque_inputs, ctypes.c_int,
                                         type(self.sets), ctypes.POINTER(ctypes.c_byte), self.torque_outputs,
                                         self.pattern)(("cdpr_point_mass_torques", lib))
        self.kinematics = ctypes.PYFUNCTYPE(ctypes.c_int, ctypes.c_int, self.model, self.state,
                                            self.kinematics_outputs)(("cdpr_point_mass_kinematics", lib))
        self.references = ctypes.PYFUNCTYPE(ctypes.c_int, ctypes.c_int, self.model, self.reference_inputs, ctypes.c_int,
                                            type(self.sets), ctypes.POINTER(ctypes.c_byte), self.reference_outputs,
                                            self.pattern)(("cdpr_point_mass_references", lib))


@lru_cache(maxsize=None)
def _kernels(n):
    return _Kernels(library(), n)


class _Arrays:
    """The C arrays of one model's kernel calls."""

    def __init__(self, model):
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
        self.step_inputs, self.next = k.step_inputs(), k.state()
        self.tension_inputs, self.tensions = k.tension_inputs(), k.tensions()
        self.torque_inputs, self.torque_outputs = k.torque_inputs(), k.torque_outputs()
        self.reference_inputs, self.reference_outputs = k.reference_inputs(), k.reference_outputs()
        self.kinematics_inputs, self.kinematics_outputs = k.state(), k.kinematics_outputs()
        self.hint, self.active_set = k.pattern(), k.pattern()


_arrays = {}                              # id(model) -> its _Arrays


def _arrays_of(model):
    arrays = _arrays.get(id(model))
    if arrays is None:
        if len(_arrays) >= _MODELS_KEPT:
            _arrays.clear()
        arrays = _arrays[id(model)] = _Arrays(model)
    return arrays


def _raise_as_plain(plain, *args):
    """Run the plain-float function where its kernel reported a domain error: it raises it."""
    plain(*args)
    raise RuntimeError(f"the kernel of {plain.__module__}.{plain.__name__} found the state out of the domain, "
                       f"the plain-float code did not: {args}")


def _step_state(state, tau, h, model):
    a = _arrays_of(model)
    a.step_inputs[:] = (*state, *tau, h)
    if a.kernels.step(a.n, a.parameters, a.step_inputs, a.next):
        _raise_as_plain(point_mass.step_state, state, tau, h, model)
    return tuple(a.next[:])


def _cable_tensions(x, y, vx, vy, tau, model):
    a = _arrays_of(model)
    a.tension_inputs[:] = (x, y, vx, vy, *tau)
    if a.kernels.cable_tensions(a.n, a.parameters, a.tension_inputs, a.tensions):
        _raise_as_plain(point_mass.cable_tensions, x, y, vx, vy, tau, model)
    return a.tensions[:]


def _distributed_torques(state, reference, kp, kd, model, lower, upper, hint=None):
    a = _arrays_of(model)
    k = a.kernels
    a.torque_inputs[:] = (*state, *reference, *kp, *kd, *lower, *upper)
    if hint is not None:
        a.hint[:] = hint
    found = k.torques(a.n, a.parameters, a.torque_inputs, k.n_sets, k.sets, None if hint is None else a.hint,
                      a.torque_outputs, a.active_set)
    if found < 0:
        _raise_as_plain(control.distributed_torques, state, reference, kp, kd, model, lower, upper, hint)
    outputs = a.torque_outputs[:]
    # found: bit 0 saturated, bit 1 the active set is the hint
    return (outputs[0], outputs[1]), outputs[2:], bool(found & 1), hint if found & 2 else tuple(a.active_set[:])


def _cable_kinematics(x, y, vx, vy, model):
    a = _arrays_of(model)
    n = a.n
    a.kinematics_inputs[:] = (x, y, vx, vy)
    if a.kernels.kinematics(n, a.parameters, a.kinematics_inputs, a.kinematics_outputs):
        _raise_as_plain(point_mass.cable_kinematics, x, y, vx, vy, model)
    outputs = a.kinematics_outputs[:]
    return outputs[:n], outputs[n:2 * n], outputs[2 * n:]


def _joint_references(reference, model, lower, upper, hint=None):
    a = _arrays_of(model)
    k, n = a.kernels, a.n
    a.reference_inputs[:] = (*reference, *lower, *upper)
    if hint is not None:
        a.hint[:] = hint
    found = k.references(n, a.parameters, a.reference_inputs, k.n_sets, k.sets, None if hint is None else a.hint,
                         a.reference_outputs, a.active_set)
    if found < 0:
        _raise_as_plain(point_mass.joint_references, reference, model, lower, upper, hint)
    outputs = a.reference_outputs[:]
    # found: bit 0 saturated, bit 1 the active set is the hint
    return (outputs[:n], outputs[n:2 * n], outputs[2 * n:3 * n], outputs[3 * n:], bool(found & 1),
            hint if found & 2 else tuple(a.active_set[:]))


if library() is None:
    step_state = cable_tensions = cable_kinematics = distributed_torques = joint_references = None
else:
    step_state, cable_tensions, cable_kinematics, distributed_torques, joint_references = (
        _step_state, _cable_tensions, _cable_kinematics, _distributed_torques, _joint_references)
