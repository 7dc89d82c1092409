"""The FMI plumbing every component shares, so that a component file holds only its equations.

Declarations
    A component subclasses :class:`Component` and declares its variables in ``__init__``, in the
    order they appear in ``modelDescription.xml``: :meth:`~Component.parameter` (Real, with bounds),
    :meth:`~Component.integer_parameter`, :meth:`~Component.boolean_parameter`,
    :meth:`~Component.choice_parameter` (a String among named choices), :meth:`~Component.input`,
    :meth:`~Component.output` and :meth:`~Component.flag` (a Boolean output). A list start value
    declares an array ``name[1]`` ... ``name[n]``, read and written through the list, which the
    component updates in place (``self.T[:] = ...``). Every parameter is fixed.

Life cycle
    An instance is in one :class:`Mode` at a time:

    ``INSTANTIATED`` (fmi2Instantiate)
        Variables hold their start values or what the host set; reading an output returns it as
        it is; doStep is refused.
    ``INITIALIZATION`` (fmi2EnterInitializationMode)
        Parameters and inputs may be set. The first output read builds the state: ``PROVISIONAL``.
    ``PROVISIONAL`` (still Initialization Mode)
        The base checked the parameters set so far and ran ``initialize()``, so that outputs read
        here come from them, not from the start values (libcosim propagates them before the first
        step). Setting a parameter returns to ``INITIALIZATION``.
    ``STEPPING`` (fmi2ExitInitializationMode succeeded)
        Parameters checked, ``initialize()`` and ``evaluate()`` ran; doStep advances the time; a
        fixed Real parameter set now is refused. A refused exitInitializationMode leaves the instance
        ``INSTANTIATED``.

    fmi2Terminate changes nothing (the host frees the instance next). fmi2SetFMUstate restores the
    mode the state was saved in, with the variables, the time and ``state_attributes``.

    Apart from the mode, the outputs are *stale* once a step is taken or an input they depend on
    is set: they are evaluated again when the host next reads one (getReal, getBoolean) or when the
    component asks for it in ``step()`` (:meth:`~Component.refresh_outputs`). ``evaluate()`` runs
    again after an input is set only if an output it sets declares a dependency on that input;
    on-demand methods run again after any input is set. So outputs with direct feedthrough are
    valid right after the inputs are set, before doStep, and a step costs no evaluation that
    nobody reads.

Hooks a component implements
    ``initialize()``
        Build the state from the parameters, once the base checked their bounds and choices.
    ``evaluate()``
        Set the outputs from the state, the inputs and ``self.time``. Outputs declared with
        ``on_demand=method`` are instead set by ``method``, run after ``evaluate()`` when the host
        first reads one of them (once per state and inputs); several outputs may share one method.
    ``step(t, h)``
        Advance the state from ``t`` to ``t + h`` with the inputs held.
    ``state_attributes``
        Names of the internal state beyond the FMI variables (integrator state, warm starts), saved
        with the FMU state; what ``initialize()`` derives from the parameters is derived again on
        restore.

Hooks a component calls
    :meth:`~Component.refresh_outputs`
        In ``step()``, when the step uses what ``evaluate()`` or an on-demand method computed from
        the inputs it steps with.
    :meth:`~Component.finite_state`
        In a plant's ``step()``: the new state, refused unless every value is finite, naming the
        variable.
    :meth:`~Component.outputs_writer`
        In ``__init__``: one function that sets several outputs from a kernel's flat results.
    :meth:`~Component.resource`, :meth:`~Component.fail`
        A file bundled in the FMU; log a reason.

Failures
    An exception raised in a hook is logged with its reason, naming the instance and the call (and
    the time, once stepping); pythonfmu then reports fmi2Discard from doStep and fmi2Fatal from any
    other call. Components raise the :mod:`fmus.errors` classes. The base itself refuses doStep
    outside ``STEPPING``, non-finite input values at setReal (a non-finite parameter at
    initialization) and fixed Real parameters set in ``STEPPING``.

The base also writes what pythonfmu leaves out of ``modelDescription.xml``: units, min/max, output
dependencies and InitialUnknowns.
"""
import copy
import enum
import functools
import json
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Status

from cdpr import __version__
from cdpr.robot import Robot, load_robot
from fmus.errors import InputError, ParameterError, StateError

# Exponents of the SI base units (kg, m, s, rad) of every unit a component may declare.
ROBOT_FILE = "robot.toml"   # the robot an FMU is built for, in its resources (fmus/build.py stages it)
UNITS = {
    "1": {}, "s": {"s": 1}, "1/s": {"s": -1}, "1/s2": {"s": -2},
    "m": {"m": 1}, "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2},
    "kg": {"kg": 1}, "kg.m": {"kg": 1, "m": 1}, "kg.m2": {"kg": 1, "m": 2},
    "N": {"kg": 1, "m": 1, "s": -2}, "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m.s": {"kg": 1, "m": 2, "s": -1},
    "rad": {"rad": 1}, "rad/s": {"rad": 1, "s": -1}, "rad/s2": {"rad": 1, "s": -2},
    "N/s": {"kg": 1, "m": 1, "s": -3}, "N.s/m": {"kg": 1, "s": -1}, "rad.s": {"rad": 1, "s": 1},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1}, "N.m/(rad.s)": {"kg": 1, "m": 2, "s": -3, "rad": -1},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
}

# Units with a physical quantity get a TypeDefinition; display units for what people read in mm
# and degrees: unit -> (type name, quantity, display unit or None)
QUANTITIES = {
    "s": ("Time", "Time", None), "m": ("Length", "Length", "mm"),
    "m/s": ("Velocity", "Velocity", "mm/s"), "m/s2": ("Acceleration", "Acceleration", None),
    "kg": ("Mass", "Mass", None), "kg.m2": ("MomentOfInertia", "MomentOfInertia", None),
    "N": ("Force", "Force", None), "N.m": ("Torque", "Torque", None),
    "N.m.s": ("RotationalDampingCoefficient", "RotationalDampingCoefficient", None),
    "N.s/m": ("TranslationalDampingCoefficient", "TranslationalDampingCoefficient", None),
    "rad": ("Angle", "Angle", "deg"), "rad/s": ("AngularVelocity", "AngularVelocity", "deg/s"),
    "rad/s2": ("AngularAcceleration", "AngularAcceleration", None),
}
DISPLAY_UNITS = {"mm": 1000.0, "mm/s": 1000.0, "deg": 180.0 / math.pi, "deg/s": 180.0 / math.pi}


class Mode(enum.Enum):
    """Where an instance is in the FMI life cycle (see the module docstring)."""

    INSTANTIATED = "instantiated"
    INITIALIZATION = "initialization"
    PROVISIONAL = "provisional"
    STEPPING = "stepping"


# The per-call paths compare with these names: a member looked up on its Enum class costs 60 ns more.
INSTANTIATED, INITIALIZATION, PROVISIONAL, STEPPING = Mode
BUILT = frozenset({PROVISIONAL, STEPPING})     # the modes in which initialize() has built the state
COMPILED = 64          # compiled readers (or writers) kept per instance; a host reading ever new lists
# array elements in a row read and written one by one up to this many, as one slice beyond (measured:
# a slice costs ~90 ns, an element ~7 ns)
SLICED = 12


class Component(Fmi2Slave):
    """Base of every cdpr-cosim FMU (not an FMU itself)."""

    author = "cdpr-cosim"
    license = "MIT"
    version = __version__
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=0.001)
    state_attributes: tuple[str, ...] = ()

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.time = 0.0
        self._mode = INSTANTIATED
        self._stale = False        # inputs set or a step taken since the outputs were last evaluated
        self._meta = {}            # variable name -> (unit, min, max)
        self._dependencies = {}    # output name -> tuple of input base names
        self._bounds = []          # (base name, min, max, strict) of Real parameters to check
        self._choices = []         # (name, allowed values) of String parameters to check
        self._inputs = []          # base names of inputs
        self._reals = {}           # value reference -> (base name, index or None) of a Real
        self._booleans = {}        # the same of a Boolean
        self._real_parameters = set()   # value references of the Real parameters (all fixed)
        self._demands = []         # the on-demand methods, each once
        self._every_demand = frozenset()    # their indices
        self._on_demand = {}       # output base name -> its method's index in _demands
        # indices of the on-demand methods not run since evaluate(), replaced whole (not updated in
        # place): most steps set it back to every method, without making a set
        self._pending = frozenset()
        self._readers, self._boolean_readers, self._writers = {}, {}, {}   # tuple of value references -> function

    # -- declarations ------------------------------------------------------------------------
    def parameter(self, name: str, start: float | Sequence[float], unit: str, description: str,
                  minimum: float | None = None, maximum: float | None = None, strict: bool = False) -> None:
        """Declare a fixed Real parameter (a list ``start`` declares ``name[1]`` ... ``name[n]``).

        ``minimum``/``maximum`` are inclusive bounds checked at initialization, ``strict`` makes the
        minimum exclusive (a mass must be > 0).
        """
        self._declare(name, start, unit, description, Fmi2Causality.parameter, Fmi2Variability.fixed,
                      minimum, maximum)
        self._bounds.append((name, minimum, maximum, strict))

    def integer_parameter(self, name: str, start: int, description: str) -> None:
        """Declare a fixed Integer parameter (a count); ``initialize()`` checks its range."""
        self._fixed(Integer, name, int(start), description)

    def boolean_parameter(self, name: str, start: bool, description: str) -> None:
        """Declare a fixed Boolean parameter (a switch)."""
        self._fixed(Boolean, name, bool(start), description)

    def choice_parameter(self, name: str, start: str, choices: Sequence[str], description: str) -> None:
        """Declare a fixed String parameter that must be one of ``choices``, checked at initialization."""
        self._fixed(String, name, start, description)
        self._choices.append((name, tuple(choices)))

    def input(self, name: str, start: float | Sequence[float], unit: str, description: str) -> None:
        """Declare a continuous Real input (a list ``start`` declares an array)."""
        self._declare(name, start, unit, description, Fmi2Causality.input, Fmi2Variability.continuous)
        self._inputs.append(name)

    def output(self, name: str, start: float | Sequence[float], unit: str | Sequence[str], description: str,
               depends_on: Sequence[str] = (), on_demand: Callable[[], None] | None = None) -> None:
        """Declare a Real output; ``depends_on`` names the inputs it has direct feedthrough from. An
        array may give a ``unit`` per element (a wrench: ``("N", "N", "N.m")``).

        ``on_demand``, a method that sets this output (and every other declared with the same
        method), runs when a host first reads one of them after ``evaluate()``, instead of
        ``evaluate()`` setting them: outputs that nobody reads cost nothing.
        """
        self._declare(name, start, unit, description, Fmi2Causality.output, Fmi2Variability.continuous,
                      on_demand=on_demand)
        self._dependencies[name] = tuple(depends_on)

    def flag(self, name: str, start: bool | Sequence[bool], description: str, depends_on: Sequence[str] = (),
             on_demand: Callable[[], None] | None = None) -> None:
        """Declare a Boolean output (a list ``start`` declares an array); ``depends_on`` and
        ``on_demand`` as for outputs."""
        setattr(self, name, list(start) if isinstance(start, (list, tuple)) else bool(start))
        self._demanded_by(name, on_demand)
        array = getattr(self, name)
        for index, full_name in self._elements(name):
            getter = None if index is None else (lambda index=index: array[index])
            self._booleans[self._register(Boolean(full_name, causality=Fmi2Causality.output, getter=getter,
                                                  variability=Fmi2Variability.discrete, description=description))
                           ] = (name, index)
        self._dependencies[name] = tuple(depends_on)

    def _fixed(self, kind, name, start, description):
        setattr(self, name, start)
        vr = self._register(kind(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                                 description=description))
        if kind is Boolean:
            self._booleans[vr] = (name, None)

    def _declare(self, name, start, unit, description, causality, variability, minimum=None, maximum=None,
                 on_demand=None):
        setattr(self, name, list(start) if isinstance(start, (list, tuple)) else float(start))
        elements = self._elements(name)
        units = [unit] * len(elements) if isinstance(unit, str) else list(unit)
        if len(units) != len(elements) or not set(units) <= UNITS.keys():
            raise KeyError(f"{name}: units {units} must be one per element ({len(elements)}), each in fmus.base.UNITS")
        self._demanded_by(name, on_demand)
        for (index, full_name), unit in zip(elements, units):
            self._meta[full_name] = (unit, minimum, maximum)
            getter, setter = self._accessors(name, index)
            vr = self._register(Real(full_name, causality=causality, variability=variability,
                                     description=description, getter=getter, setter=setter))
            self._reals[vr] = (name, index)
            if causality == Fmi2Causality.parameter:
                self._real_parameters.add(vr)

    def _register(self, variable):
        self.register_variable(variable)
        return variable.value_reference

    def _demanded_by(self, name, method):
        if not name.isidentifier():
            raise ValueError(f"{name!r} is not a Python identifier: a variable's base name is an attribute")
        if method is not None:
            if method not in self._demands:
                self._demands.append(method)
                self._every_demand = frozenset(range(len(self._demands)))
            self._on_demand[name] = self._demands.index(method)

    def _elements(self, name):
        value = getattr(self, name)
        if isinstance(value, list):
            return [(i, f"{name}[{i + 1}]") for i in range(len(value))]
        return [(None, name)]

    def _accessors(self, name, index):
        demanded = name in self._on_demand          # set by its method, not by a host
        if index is None:
            return (lambda: getattr(self, name)), None if demanded else (lambda v: setattr(self, name, float(v)))
        array = getattr(self, name)
        return (lambda: array[index]), None if demanded else (lambda v: array.__setitem__(index, float(v)))

    def resource(self, *parts: str) -> Path:
        """Path of a file bundled in this FMU's resources folder.

        Files are read from there, not through a module's ``__file__``: a module may have been
        imported by another FMU of the same process, whose folder can be gone by now.
        """
        return Path(self.resources).joinpath(*parts)

    def robot(self) -> Robot:
        """The description of the robot this FMU was built for (:data:`ROBOT_FILE` in its resources)."""
        return load_robot(self.resource(ROBOT_FILE))

    # -- what components implement ------------------------------------------------------------
    def initialize(self) -> None:
        """Build the state from the parameters."""

    def evaluate(self) -> None:
        """Set the outputs from the state, the inputs and ``self.time``."""

    def step(self, t: float, h: float) -> None:
        """Advance the state from ``t`` to ``t + h``."""

    # -- what components call -----------------------------------------------------------------
    def refresh_outputs(self) -> None:
        """Evaluate the outputs, on-demand ones included, if an input was set since they were last evaluated.

        For a ``step()`` that uses what ``evaluate()`` or an on-demand method computed from the
        inputs it steps with: the host need not have read the outputs after setting them.
        """
        if self._stale:
            self._evaluate_outputs()
        if self._pending:
            self._demand(self._pending)

    def outputs_writer(self, *names: str) -> Callable[[Sequence[float]], None]:
        """A function setting the outputs ``names`` (arrays whole) from one sequence of their values in
        that order, compiled once: a kernel's results stored without a list per array."""
        return functools.partial(_compiled_writer([(name, index) for name in names
                                                   for index, _ in self._elements(name)]), self)

    def require_below(self, low: str, high: str) -> None:
        """Refuse the parameters unless ``low`` is below ``high`` (two scalar parameters of one unit):
        :class:`~fmus.errors.ParameterError` naming both values."""
        if not getattr(self, low) < getattr(self, high):
            raise ParameterError(f"{low} = {getattr(self, low):g}{self._unit_suffix(low)} must be below "
                                 f"{high} = {getattr(self, high):g}{self._unit_suffix(high)}")

    def finite_state(self, state: Sequence[float], names: Sequence[str]) -> Sequence[float]:
        """``state`` if every value is finite, else :class:`~fmus.errors.StateError` naming the first that is not.

        Parameters
        ----------
        state : sequence of float
            A state computed by ``step()``.
        names : sequence of str
            The declared variable each value is published as (its unit is named with it).

        Returns
        -------
        sequence of float
            ``state`` itself.
        """
        if math.isfinite(sum(state)):         # a NaN or an infinity anywhere makes the sum one
            return state
        for name, value in zip(names, state):
            if not math.isfinite(value):
                raise StateError(f"state {name} = {value}{self._unit_suffix(name)} is not finite")
        return state                          # finite values whose sum overflows

    def fail(self, reason: str) -> None:
        """Log ``reason`` as an error of this instance (the FMI logger shows it to the user)."""
        self.log(f"{self.instance_name}: {reason}", Fmi2Status.error)

    # -- FMI ------------------------------------------------------------------------------------
    def setup_experiment(self, start_time: float, stop_time: float | None, tolerance: float | None) -> None:
        self.time = start_time

    def enter_initialization_mode(self) -> None:
        self._mode = INITIALIZATION

    def exit_initialization_mode(self) -> None:
        self._mode, self._stale = INSTANTIATED, False    # until the state is built: doStep stays refused
        self._pending = frozenset()
        try:
            self._check_parameters()
            self.initialize()
            self._evaluate()
        except Exception as exc:   # the reason is logged, then pythonfmu reports the failure
            self.fail(f"initialization refused: {exc}")
            raise
        self._mode = STEPPING

    def _initialize_provisionally(self):
        """Outputs read in Initialization Mode come from the parameters set so far, not the start
        values: masters such as libcosim propagate them there before the first step."""
        try:
            self._check_parameters()
            self.initialize()
        except Exception as exc:
            self.fail(f"outputs in initialization mode could not be computed: {exc}")
            raise
        self._mode, self._stale = PROVISIONAL, True

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._mode is not STEPPING:
            self.fail(f"doStep at t = {current_time:.6g} s refused: called before initialization")
            return False
        try:
            self.step(current_time, step_size)
            self.time = current_time + step_size
            self._stale = True        # outputs are evaluated when first read: often inputs change first
        except Exception as exc:
            self.fail(f"doStep from t = {current_time:.6g} s to {current_time + step_size:.6g} s failed: {exc}")
            return False
        return True

    # get_real, get_boolean and set_real run several times per step, mostly with the same value
    # references: each list of them is compiled once into one function (a reference that is not
    # there, or a read-only one set, is a KeyError)
    def set_real(self, vrs: Sequence[int], values: Sequence[float]) -> None:
        key = tuple(vrs)
        write, parameters, evaluated = self._writers.get(key) or self._writer(key)
        if not math.isfinite(sum(values)) and any(       # a NaN or an infinity anywhere makes the sum one
                not math.isfinite(v) and vr not in self._real_parameters for vr, v in zip(vrs, values)) or (
                parameters and self._mode is STEPPING):
            self._refuse_set(vrs, values)   # a non-finite parameter is refused at initialization
        write(self, values)
        if parameters and self._mode is PROVISIONAL:
            self._mode = INITIALIZATION            # built again from the new parameters when read
        if self._mode is not INSTANTIATED:
            if evaluated:
                self._stale = True
            self._pending = self._every_demand

    def get_real(self, vrs: Sequence[int]) -> list[float]:
        return self._read(vrs, self._reals, self._readers)

    def get_boolean(self, vrs: Sequence[int]) -> list[bool]:
        return self._read(vrs, self._booleans, self._boolean_readers)

    def _read(self, vrs, variables, readers):
        if self._mode is INITIALIZATION:
            self._initialize_provisionally()
        if self._stale:
            self._evaluate_outputs()
        key = tuple(vrs)
        return (readers.get(key) or self._reader(key, variables, readers))(self)

    def _reader(self, vrs, variables, readers):
        elements = [variables[vr] for vr in vrs]
        demands = frozenset(self._on_demand[name] for name, _ in elements if name in self._on_demand)
        if len(readers) >= COMPILED:
            readers.clear()
        readers[vrs] = _compiled_reader(elements, demands)
        return readers[vrs]

    def _writer(self, vrs):
        elements = [self._reals[vr] for vr in vrs]
        for vr, (name, _) in zip(vrs, elements):
            if name in self._on_demand:
                raise KeyError(f"{self.vars[vr].name} is computed on demand: it cannot be set")
        names = {name for name, _ in elements}
        # evaluate() runs again only if an output it sets depends on one of these (or they are parameters)
        evaluated = any(output not in self._on_demand and not names.isdisjoint(inputs)
                        for output, inputs in self._dependencies.items())
        parameters = not self._real_parameters.isdisjoint(vrs)
        if len(self._writers) >= COMPILED:
            self._writers.clear()
        self._writers[vrs] = _compiled_writer(elements), parameters, evaluated or parameters
        return self._writers[vrs]

    def _refuse_set(self, vrs, values):
        """Refuse a setReal with the reason logged (pythonfmu reports the exception as fmi2Fatal)."""
        for vr, value in zip(vrs, values):
            name = self.vars[vr].name
            if not math.isfinite(value) and vr not in self._real_parameters:
                error = InputError(f"{self.vars[vr].causality.name} {name} = {value} is not finite")
                break
            if vr in self._real_parameters and self._mode is STEPPING:
                error = ParameterError(f"parameter {name} is fixed: it cannot be set after initialization")
                break
        self.fail(f"setReal at t = {self.time:.6g} s refused: {error}")
        raise error

    def _evaluate_outputs(self):
        self._stale = False
        try:
            self._evaluate()
        except Exception as exc:
            self.fail(f"outputs at t = {self.time:.6g} s could not be evaluated: {exc}")
            raise

    def _evaluate(self):
        self.evaluate()
        self._pending = self._every_demand

    def _demand(self, which):
        """Run the on-demand methods numbered in ``which`` that have not run since ``evaluate()``."""
        for index in sorted(which & self._pending):
            self._pending = self._pending - {index}
            try:
                self._demands[index]()
            except Exception as exc:
                self.fail(f"outputs at t = {self.time:.6g} s could not be evaluated: {exc}")
                raise

    def _check_parameters(self):
        for name, minimum, maximum, strict in self._bounds:
            value = getattr(self, name)
            for index, full_name in self._elements(name):
                v = value if index is None else value[index]
                unit = self._unit_suffix(full_name)
                if not math.isfinite(v):
                    raise ParameterError(f"parameter {full_name} = {v}{unit} is not finite")
                if minimum is not None and (v <= minimum if strict else v < minimum):
                    raise ParameterError(f"parameter {full_name} = {v:g}{unit} must be "
                                         f"{'>' if strict else '>='} {minimum:g}")
                if maximum is not None and v > maximum:
                    raise ParameterError(f"parameter {full_name} = {v:g}{unit} must be <= {maximum:g}")
        for name, choices in self._choices:
            value = getattr(self, name)
            if value not in choices:
                raise ParameterError(f"parameter {name} = {value!r} must be one of {', '.join(map(repr, choices))}")

    def _unit_suffix(self, name):
        """`` kg`` after a value of the variable ``name`` (nothing for a dimensionless one)."""
        unit = self._meta[name][0]
        return "" if unit == "1" else f" {unit}"

    # -- FMU state ------------------------------------------------------------------------------
    def _get_fmu_state(self):
        built = self._mode in BUILT
        return {
            "time": self.time, "mode": self._mode.value,
            "variables": {vr: copy.deepcopy(v.getter()) for vr, v in self.vars.items() if v.setter is not None},
            "internal": {name: copy.deepcopy(getattr(self, name)) for name in self.state_attributes if built},
        }

    def _set_fmu_state(self, state):
        for vr, value in state["variables"].items():
            self.vars[int(vr)].setter(copy.deepcopy(value))
        self.time = state["time"]
        self._pending = frozenset()
        mode = Mode(state["mode"])
        if mode in BUILT:
            self.initialize()
            for name, value in state["internal"].items():
                setattr(self, name, copy.deepcopy(value))
        self._mode, self._stale = mode, mode in BUILT

    @staticmethod
    def _fmu_state_to_bytes(state):
        return json.dumps(_tagged(state), allow_nan=True).encode()

    @staticmethod
    def _fmu_state_from_bytes(data):
        return _untagged(json.loads(data.decode()))

    # -- model description ----------------------------------------------------------------------
    def to_xml(self, model_options: dict[str, str] | None = None) -> Element:
        root = super().to_xml(model_options or {})
        variables = root.find("ModelVariables")
        index_of, input_indices = {}, {}
        for i, element in enumerate(variables, start=1):
            name = element.get("name")
            index_of[name] = i
            base = name.split("[")[0]
            if element.get("causality") == "input":
                input_indices.setdefault(base, []).append(i)
            if name in self._meta:
                unit, minimum, maximum = self._meta[name]
                real = element.find("Real")
                if unit in QUANTITIES:
                    real.set("declaredType", QUANTITIES[unit][0])
                real.set("unit", unit)
                if minimum is not None:
                    real.set("min", f"{minimum:.16g}")
                if maximum is not None:
                    real.set("max", f"{maximum:.16g}")
        used = sorted({meta[0] for meta in self._meta.values()})
        root.insert(1, self._unit_definitions(used))
        root.insert(2, self._type_definitions(used))
        root.remove(root.find("ModelStructure"))
        structure = SubElement(root, "ModelStructure")
        outputs = SubElement(structure, "Outputs")
        initial = SubElement(structure, "InitialUnknowns")
        for name, i in index_of.items():
            base = name.split("[")[0]
            if base not in self._dependencies:
                continue
            depends = sorted(j for d in self._dependencies[base] for j in input_indices[d])
            attributes = {"index": str(i), "dependencies": " ".join(map(str, depends))}
            SubElement(outputs, "Unknown", attributes)
            SubElement(initial, "Unknown", {"index": str(i)})
        return root

    @staticmethod
    def _unit_definitions(units):
        definitions = Element("UnitDefinitions")
        for unit in units:
            element = SubElement(definitions, "Unit", {"name": unit})
            SubElement(element, "BaseUnit", {k: str(v) for k, v in UNITS[unit].items()})
            display = QUANTITIES.get(unit, (None, None, None))[2]
            if display:
                SubElement(element, "DisplayUnit", {"name": display, "factor": f"{DISPLAY_UNITS[display]:.16g}"})
        return definitions

    @staticmethod
    def _type_definitions(units):
        definitions = Element("TypeDefinitions")
        for unit in units:
            if unit in QUANTITIES:
                name, quantity, display = QUANTITIES[unit]
                simple = SubElement(definitions, "SimpleType", {"name": name})
                attributes = {"quantity": quantity, "unit": unit}
                if display:
                    attributes["displayUnit"] = display
                SubElement(simple, "Real", attributes)
        return definitions


def _compiled_reader(elements, demands):
    """A function of a component returning the values of ``elements`` (``(base name, index or
    None)`` each) as a list, in one expression (``[s.x, s.T[0], s.T[1], *s.W[0:16]]``), after the on-demand
    methods numbered in ``demands``."""
    values = ", ".join(place if count == 1 else f"*{place}" for place, count in _places(elements))
    demand = "    if s._pending and not DEMANDS.isdisjoint(s._pending):\n        s._demand(DEMANDS)\n"
    return _compiled(f"def read(s):\n{demand if demands else ''}    return [{values}]\n", "read", DEMANDS=demands)


def _compiled_writer(elements):
    """A function of a component and a list of values setting ``elements`` (as for
    :func:`_compiled_reader`) to them in order, arrays in place."""
    lines, position = [], 0
    for place, count in _places(elements):
        lines.append(f"    {place} = v[{position}]\n" if count == 1 else
                     f"    {place} = v[{position}:{position + count}]\n")
        position += count
    return _compiled("def write(s, v):\n" + "".join(lines), "write")


def _places(elements):
    """``(place, count)``: where the values of ``elements`` live, more than :data:`SLICED` consecutive
    elements of one array as one slice: ``("s.x", 1)``, ``("s.T[1]", 1)``, ``("s.W[0:16]", 16)``."""
    runs = []                          # [name, first index or None, count]
    for name, index in elements:
        if index is not None and runs and runs[-1][0] == name and runs[-1][1] is not None \
                and runs[-1][1] + runs[-1][2] == index:
            runs[-1][2] += 1
        else:
            runs.append([name, index, 1])
    places = []
    for name, first, count in runs:
        if first is None:
            places.append((f"s.{name}", 1))
        elif count > SLICED:
            places.append((f"s.{name}[{first}:{first + count}]", count))
        else:
            places.extend((f"s.{name}[{i}]", 1) for i in range(first, first + count))
    return places


def _compiled(source, name, **namespace):
    exec(compile(source, f"<fmus.base {name}>", "exec"), namespace)
    return namespace[name]


def _tagged(value):
    """JSON-ready copy of plain data that keeps tuples apart from lists."""
    if isinstance(value, tuple):
        return {"__tuple__": [_tagged(v) for v in value]}
    if isinstance(value, list):
        return [_tagged(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _tagged(v) for k, v in value.items()}
    return value


def _untagged(value):
    if isinstance(value, dict):
        if set(value) == {"__tuple__"}:
            return tuple(_untagged(v) for v in value["__tuple__"])
        return {k: _untagged(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_untagged(v) for v in value]
    return value
