"""Physics and control maths of planar cable-driven parallel robots: pure functions on plain data.

No FMI, no files except the robot descriptions, no printing. Imported by the FMUs (bundled into
every ``.fmu``) and by the orchestrator (reference simulations, analysis).
"""
import os

__version__ = "0.3.0"     # of the package and of every FMU (pyproject.toml reads it)

# BLAS worker threads buy nothing on these small matrices, and with them the process was seen to
# corrupt its heap at exit after loading pythonfmu FMUs (glibc TLS teardown): one thread.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

