"""The FMI plumbing every component shares, so that a component file holds only its equations.

Declarations (:mod:`fmus.declarations`)
    A component subclasses :class:`Component` (this project's through
    :class:`fmus.robot_component.RobotComponent`, which reads the robot file it was built for) and
    declares its variables in ``__init__``, in the order they appear in ``modelDescription.xml``:
    :meth:`~Component.parameter` (Real, with bounds), :meth:`~Component.integer_parameter`,
    :meth:`~Component.boolean_parameter`, :meth:`~Component.choice_parameter` (a String among named
    choices), :meth:`~Component.input`, :meth:`~Component.output` and :meth:`~Component.flag` (a
    Boolean output). A list start value declares an array ``name[1]`` ... ``name[n]``, read and
    written through the list, which the component updates in place (``self.T[:] = ...``). Every
    parameter is fixed. What was declared beyond pythonfmu's variables is ``self.declaration``.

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

Beside the life cycle, which this module holds, the base's jobs are each a module of their own:
the declaration calls and the parameter checks (:mod:`fmus.declarations`), the compiled readers and
writers of getReal, getBoolean and setReal (:mod:`fmus.accessors`), the FMU state as data and JSON
(:mod:`fmus.fmu_state`), and what pythonfmu leaves out of ``modelDescription.xml``: units, min/max,
output dependencies and InitialUnknowns (:mod:`fmus.model_description`). None imports ``cdpr``: what
a component needs from it, the component hands in.
"""
import enum
import functools
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypeVar
from xml.etree.ElementTree import Element

from pythonfmu import Fmi2Slave
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Status

from fmus import accessors, fmu_state, model_description
from fmus.accessors import Reader, Writing
from fmus.declarations import Declaring, check_parameters, unit_suffix
from fmus.errors import ComponentError, InputError, ParameterError, StateError
from fmus.fmu_state import FmuState

Value = TypeVar("Value", float, bool)    # what a compiled reader returns: the Reals' values or the Booleans'
State = TypeVar("State", bound=Sequence[float])


class Mode(enum.Enum):
    """Where an instance is in the FMI life cycle (see the module docstring)."""

    INSTANTIATED = "instantiated"
    INITIALIZATION = "initialization"
    PROVISIONAL = "provisional"
    STEPPING = "stepping"


# The per-call paths compare with these names: a member looked up on its Enum class costs 60 ns more.
INSTANTIATED, INITIALIZATION, PROVISIONAL, STEPPING = Mode
BUILT = frozenset({PROVISIONAL, STEPPING})     # the modes in which initialize() has built the state


class Component(Declaring, Fmi2Slave):
    """Base of every FMU component (not an FMU itself); the declaration calls are :class:`Declaring`'s."""

    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=0.001)
    state_attributes: tuple[str, ...] = ()

    def __init__(self, **kwargs: Any) -> None:   # pythonfmu's (instance_name, resources, ...), passed on
        super().__init__(**kwargs)
        self.time = 0.0
        self._mode = INSTANTIATED
        self._stale = False        # inputs set or a step taken since the outputs were last evaluated
        # indices of the on-demand methods not run since evaluate(), replaced whole (not updated in
        # place): most steps set it back to every method, without making a set
        self._pending: frozenset[int] = frozenset()
        # tuple of value references -> function
        self._readers: dict[tuple[int, ...], Reader[float]] = {}
        self._boolean_readers: dict[tuple[int, ...], Reader[bool]] = {}
        self._writers: dict[tuple[int, ...], Writing] = {}

    def resource(self, *parts: str) -> Path:
        """Path of a file bundled in this FMU's resources folder.

        Files are read from there, not through a module's ``__file__``: a module may have been
        imported by another FMU of the same process, whose folder can be gone by now.
        """
        return Path(self.resources).joinpath(*parts)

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
        return functools.partial(accessors.outputs_writer(self, names), self)

    def require_below(self, low: str, high: str) -> None:
        """Refuse the parameters unless ``low`` is below ``high`` (two scalar parameters of one unit):
        :class:`~fmus.errors.ParameterError` naming both values."""
        if not getattr(self, low) < getattr(self, high):
            raise ParameterError(f"{low} = {getattr(self, low):g}{unit_suffix(self.declaration, low)} must be "
                                 f"below {high} = {getattr(self, high):g}{unit_suffix(self.declaration, high)}")

    def finite_state(self, state: State, names: Sequence[str]) -> State:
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
                raise StateError(f"state {name} = {value}{unit_suffix(self.declaration, name)} is not finite")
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
            check_parameters(self, self.declaration)
            self.initialize()
            self._evaluate()
        except Exception as exc:   # the reason is logged, then pythonfmu reports the failure
            self.fail(f"initialization refused: {exc}")
            raise
        self._mode = STEPPING

    def _initialize_provisionally(self) -> None:
        """Outputs read in Initialization Mode come from the parameters set so far, not the start
        values: masters such as libcosim propagate them there before the first step."""
        try:
            check_parameters(self, self.declaration)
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
    # references: each list of them is compiled once into one function (fmus.accessors; a reference
    # that is not there, or a read-only one set, is a KeyError)
    def set_real(self, vrs: Sequence[int], values: Sequence[float]) -> None:
        key = tuple(vrs)
        write, parameters, evaluated = self._writers.get(key) or accessors.kept(
            self._writers, key, accessors.writer(self.declaration, key))
        if (not math.isfinite(sum(values)) and any(      # a NaN or an infinity anywhere makes the sum one
                not math.isfinite(v) and vr not in self.declaration.real_parameters for vr, v in zip(vrs, values))) or (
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
        return self._read(vrs, self._readers, "reals")

    def get_boolean(self, vrs: Sequence[int]) -> list[bool]:
        return self._read(vrs, self._boolean_readers, "booleans")

    def _read(self, vrs: Sequence[int], readers: dict[tuple[int, ...], Reader[Value]], kind: str) -> list[Value]:
        """The values of ``vrs`` by the reader compiled for them, kept in ``readers``; ``kind`` names the
        declaration's table of those variables (looked up only to compile: a read costs no lookup more)."""
        if self._mode is INITIALIZATION:
            self._initialize_provisionally()
        if self._stale:
            self._evaluate_outputs()
        key = tuple(vrs)
        return (readers.get(key) or accessors.kept(
            readers, key, accessors.reader(self.declaration, getattr(self.declaration, kind), key)))(self)

    def _refuse_set(self, vrs: Sequence[int], values: Sequence[float]) -> None:
        """Refuse a setReal with the reason logged (pythonfmu reports the exception as fmi2Fatal)."""
        error: ComponentError
        for vr, value in zip(vrs, values):
            name = self.vars[vr].name
            if not math.isfinite(value) and vr not in self.declaration.real_parameters:
                error = InputError(f"{self.vars[vr].causality.name} {name} = {value} is not finite")
                break
            if vr in self.declaration.real_parameters and self._mode is STEPPING:
                error = ParameterError(f"parameter {name} is fixed: it cannot be set after initialization")
                break
        self.fail(f"setReal at t = {self.time:.6g} s refused: {error}")
        raise error

    def _evaluate_outputs(self) -> None:
        self._stale = False
        try:
            self._evaluate()
        except Exception as exc:
            self.fail(f"outputs at t = {self.time:.6g} s could not be evaluated: {exc}")
            raise

    def _evaluate(self) -> None:
        self.evaluate()
        self._pending = self._every_demand

    def _demand(self, which: frozenset[int]) -> None:
        """Run the on-demand methods numbered in ``which`` that have not run since ``evaluate()``."""
        for index in sorted(which & self._pending):
            self._pending = self._pending - {index}
            try:
                self._demands[index]()
            except Exception as exc:
                self.fail(f"outputs at t = {self.time:.6g} s could not be evaluated: {exc}")
                raise

    # -- FMU state (fmus.fmu_state) ---------------------------------------------------------------
    def _get_fmu_state(self) -> FmuState:
        internal = {name: getattr(self, name) for name in self.state_attributes} if self._mode in BUILT else {}
        return fmu_state.saved(self.time, self._mode.value, self.vars, internal)

    def _set_fmu_state(self, state: FmuState) -> None:
        fmu_state.restore_variables(self.vars, state)
        self.time = state["time"]
        self._pending = frozenset()
        mode = Mode(state["mode"])
        if mode in BUILT:
            self.initialize()
            for name, value in fmu_state.internal(state).items():
                setattr(self, name, value)
        self._mode, self._stale = mode, mode in BUILT

    @staticmethod
    def _fmu_state_to_bytes(state: FmuState) -> bytes:
        return fmu_state.to_bytes(state)

    @staticmethod
    def _fmu_state_from_bytes(data: bytes) -> FmuState:
        return fmu_state.from_bytes(data)

    # -- model description (fmus.model_description) -------------------------------------------------
    def to_xml(self, model_options: dict[str, str] | None = None) -> Element:
        return model_description.completed(super().to_xml(model_options or {}), self.declaration)
