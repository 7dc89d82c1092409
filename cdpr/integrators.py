"""Fixed-step integration."""
from collections.abc import Callable, Sequence
from typing import Any


def rk4_step(derivative: Callable[..., Sequence[float]], state: Sequence[float], h: float,
             *args: Any) -> tuple[float, ...]:
    """One classical Runge-Kutta step (MATLAB's ode4), inputs held constant over the step.

    Parameters
    ----------
    derivative : callable
        ``derivative(state, *args)`` returning the time derivative as a sequence of floats.
    state : sequence of float
        State at the start of the step.
    h : float
        Step size (s).
    *args
        Passed unchanged to ``derivative`` (inputs held over the step, model parameters).

    Returns
    -------
    tuple of float
        State at the end of the step.
    """
    return rk4_step_from(derivative(state, *args), derivative, state, h, *args)


def rk4_step_from(k1: Sequence[float], derivative: Callable[..., Sequence[float]], state: Sequence[float],
                  h: float, *args: Any) -> tuple[float, ...]:
    """:func:`rk4_step` with its first stage ``k1 = derivative(state, *args)`` given, for a caller that
    evaluated it already (a plant reporting its cable forces at the step's start)."""
    half = 0.5 * h
    k2 = derivative([s + half * k for s, k in zip(state, k1)], *args)
    k3 = derivative([s + half * k for s, k in zip(state, k2)], *args)
    k4 = derivative([s + h * k for s, k in zip(state, k3)], *args)
    sixth = h / 6.0
    return tuple([s + sixth * (a + 2.0 * b + 2.0 * c + d) for s, a, b, c, d in zip(state, k1, k2, k3, k4)])
