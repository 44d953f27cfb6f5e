"""Where a run ran: the versions of the package and of every solver it compares, the CPU,
and each host's name and speed (the ``pinv`` yardstick, in every row of the results);
recorded in the run folder so that the report shows them from the folder alone."""

from __future__ import annotations

import functools
import os
import platform
import socket
import statistics
import time
from importlib import metadata
from pathlib import Path

import numpy as np

#: Distributions whose versions a run records.
VERSIONED = ("sns_vs_qp", "numpy", "scipy", "qpsolvers", "proxsuite", "osqp", "clarabel", "daqp",
             "quadprog", "piqp", "pin", "numba", "pandas", "matplotlib")


def versions() -> dict[str, str]:
    """Installed versions of the package and of every solver it compares."""
    found = {}
    for name in VERSIONED:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = "not installed"
    return found


def cpu_name() -> str:
    """The CPU model from /proc/cpuinfo (or the platform's word for it), with the core count."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return f"{line.split(':', 1)[1].strip()} ({os.cpu_count()} cores)"
    except OSError:
        pass
    return f"{platform.processor() or platform.machine()} ({os.cpu_count()} cores)"


#: The yardstick's matrix: the shape of the LWR's first task (3 x 7), as ``bench``'s yardstick
#: (docs/speed.md), drawn once from a fixed seed; and how many of its calls are timed.
YARDSTICK_SHAPE, YARDSTICK_CALLS = (3, 7), 2000


def host_name() -> str:
    """The name of this machine (``socket.gethostname``)."""
    return socket.gethostname()


def time_pinv() -> float:
    """The median wall time [s] of ``numpy.linalg.pinv`` of a fixed :data:`YARDSTICK_SHAPE`
    matrix over :data:`YARDSTICK_CALLS` calls, measured at each call of this function."""
    matrix = np.random.default_rng(0).standard_normal(YARDSTICK_SHAPE)
    for _ in range(YARDSTICK_CALLS // 10):  # warm up (caches, BLAS threads)
        np.linalg.pinv(matrix)
    times = []
    for _ in range(YARDSTICK_CALLS):
        start = time.perf_counter_ns()
        np.linalg.pinv(matrix)
        times.append(time.perf_counter_ns() - start)
    return statistics.median(times) * 1e-9


@functools.cache
def pinv_yardstick() -> float:
    """The host's speed [s]: :func:`time_pinv`, measured once per process. A time divided by
    it is about the same on a faster or a slower machine, so that timings from a mixed
    cluster compare (docs/sweep.md)."""
    return time_pinv()
