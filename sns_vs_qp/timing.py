"""The package's stopwatch: the time of a block, for a method's ``solve_time`` and the command line."""

from __future__ import annotations

import time


class Stopwatch:
    """Times a block with ``time.perf_counter_ns``: ``with Stopwatch() as sw: ...; sw.seconds``."""

    def __enter__(self) -> Stopwatch:
        self._start = time.perf_counter_ns()
        return self

    def __exit__(self, *exc) -> None:
        self.seconds = (time.perf_counter_ns() - self._start) * 1e-9
