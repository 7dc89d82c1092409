"""The errors of the orchestrator layer, under one base: the command line catches the base.

Each also keeps the built-in kind it has always had (a bad SSP or sweep file is a ``ValueError``,
a failed run a ``RuntimeError``), so that callers catching those still catch them.
"""
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:       # for the annotation only: this module is imported without numpy
    from orchestrator.results import Result


class OrchestratorError(Exception):
    """Bad input to the orchestrator or a run that failed; the message names the culprit."""


class SSPError(OrchestratorError, ValueError):
    """A system structure package that cannot be used; the message names file, line and element."""


class SimulationError(OrchestratorError, RuntimeError):
    """A run that could not start or could not finish; ``result`` holds every completed step."""

    def __init__(self, message: str, result: "Result | None" = None,
                 info: dict[str, Any] | None = None) -> None:
        super().__init__(message)
        self.result = result
        self.info = info or {}


class SweepError(OrchestratorError, ValueError):
    """A sweep file, its parameters or its cluster are unusable; the message names the culprit."""


class ResultsError(OrchestratorError, ValueError):
    """A results folder that cannot be read or drawn; the message names the folder and what is missing."""
