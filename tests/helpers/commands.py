"""The command line as a user runs it, and the paper A loop's constants the tests share."""
import math
import subprocess
import sys

from cdpr.control import ncgpc_gains


def ncgpc_as_ctc_gains(horizon):
    k = ncgpc_gains(horizon, 2)
    return (k[0], k[0]), (k[1], k[1])


CIRCLE = (0.2165, 8 * math.pi, 0.0, 0.0)


def cli_command(*args):
    """The argument list that runs the installed command line with ``args``."""
    return [sys.executable, "-m", "orchestrator.cli", *map(str, args)]


def cli(*args, cwd=None):
    """Run the installed command line as a user would; returns the CompletedProcess."""
    return subprocess.run(cli_command(*args), cwd=cwd, capture_output=True, text=True, timeout=300)
