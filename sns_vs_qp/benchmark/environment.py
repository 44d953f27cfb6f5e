"""Where a run ran: the versions of the package and of every solver it compares, and the
CPU; recorded in ``run.json`` so that the report shows them from the run folder alone."""

from __future__ import annotations

import os
import platform
from importlib import metadata
from pathlib import Path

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
