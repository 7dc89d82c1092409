"""SSP reader and validator, the co-simulation master on fmpy, results, metrics, plots and the CLI."""
import os
from typing import Any

# BLAS worker threads buy nothing on these small matrices, and with them the process was seen to
# corrupt its heap at exit after loading pythonfmu FMUs (glibc TLS teardown): one thread.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

__all__ = ["OrchestratorError", "SSPError", "SimulationError", "simulate"]


def __getattr__(name: str) -> Any:   # Any: a function or an exception class
    # imported on first use: the pytest plugin (orchestrator.pytest_plugin) is loaded into every pytest
    # session of an environment where the package is installed, and must not bring fmpy and numpy with it
    if name == "simulate":
        from orchestrator.stepping import simulate
        return simulate
    if name in __all__:
        from orchestrator import errors
        return getattr(errors, name)
    raise AttributeError(f"module 'orchestrator' has no attribute {name!r}")
