"""The errors of the FMU layer, all under :class:`ComponentError`.

A component raises them from its hooks; :mod:`fmus.base` logs each with its reason, naming the
instance, the call and the time, and pythonfmu reports it to the host (fmi2Discard in doStep,
fmi2Fatal elsewhere). They never cross into the host as Python exceptions.
"""


class ComponentError(Exception):
    """A component refused a call: its parameters, inputs or state are outside its model."""


class ParameterError(ComponentError, ValueError):
    """A parameter value, or a combination of them, outside its physical domain."""


class InputError(ComponentError, ValueError):
    """Input values the component cannot use: not finite, or making its law not finite."""


class StateError(ComponentError, ArithmeticError):
    """A state outside the model: not finite after a step, or past a limit the model does not describe."""
