"""SSP reader and validator, the co-simulation master on fmpy, results, metrics, plots and the CLI."""
import os

# BLAS worker threads buy nothing on these small matrices, and with them the process was seen to
# corrupt its heap at exit after loading pythonfmu FMUs (glibc TLS teardown): one thread.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from orchestrator.errors import OrchestratorError, SimulationError, SSPError
from orchestrator.stepping import simulate

__all__ = ["simulate", "OrchestratorError", "SimulationError", "SSPError"]
