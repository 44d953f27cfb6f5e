"""The ``sweep`` set: random stacks at one size n, the sweep's source of random problems.

Each problem ``i`` draws from its own generator ``numpy.random.default_rng([seed, i])``, so
any single problem can be rebuilt from ``(seed, i)``: ``levels_min`` to ``levels_max`` task
levels (2 to 4 by default), each of ``task_size_min`` to ``task_size_max`` rows (by default
1 to max(1, n // 6), so that a stack never holds more rows than joints), then the box, the
drift and the desired accelerations as in the ``random`` set (``random.random_stack``): box
widths ``box_width_min`` to ``box_width_max`` (0.5 to 5), half of the stacks feasible at a
known scale and half conflicting (``share_feasible``). docs/sweep.md says how the sweep
walks n, the number of levels, the task sizes and the box width with these parameters.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..errors import ProblemError
from ..problem import Problem
from .io import ProblemSet
from .parameters import MAX_JOINTS, check_parameters, with_overrides
from .random import random_stack


@dataclass(frozen=True)
class SweepSetParameters:
    """The generator's parameters, stored in the set file's header. ``task_size_max = 0``
    means max(1, n // 6)."""

    count: int = 40
    seed: int = 0
    n: int = 14
    levels_min: int = 2
    levels_max: int = 4
    task_size_min: int = 1
    task_size_max: int = 0
    box_width_min: float = 0.5
    box_width_max: float = 5.0
    share_feasible: float = 0.5
    share_exact: float = 0.3  # of the feasible ones, s_min = 1
    share_drift: float = 0.3
    share_offset_box: float = 0.05
    conflict_factor: float = 4.0

    def __post_init__(self) -> None:
        check_parameters(self, "sweep", ("share_feasible", "share_exact", "share_drift", "share_offset_box"))
        if not 1 <= self.n <= MAX_JOINTS:
            raise ProblemError(f"sweep set: n must be in [1, {MAX_JOINTS}], got {self.n}")
        if not 1 <= self.levels_min <= self.levels_max:
            raise ProblemError(f"sweep set: need 1 <= levels_min <= levels_max, got {self.levels_min}, "
                               f"{self.levels_max}")
        if self.task_size_max < 0 or not 1 <= self.task_size_min <= self.sizes_max:
            raise ProblemError(f"sweep set: need 1 <= task_size_min <= task_size_max (0: max(1, n // 6) = "
                               f"{max(1, self.n // 6)}), got {self.task_size_min}, {self.task_size_max}")
        if self.levels_max * self.sizes_max > 10 * self.n:
            raise ProblemError(f"sweep set: levels_max * task_size_max = {self.levels_max * self.sizes_max} rows, "
                               f"more than 10 n = {10 * self.n}")

    @property
    def sizes_max(self) -> int:
        """The largest task size: ``task_size_max``, or max(1, n // 6) when it is 0."""
        return self.task_size_max or max(1, self.n // 6)


def sweep_problem(params: SweepSetParameters, index: int) -> Problem:
    """Problem ``index`` of the sweep set with ``params`` (independent of the others)."""
    rng = np.random.default_rng([params.seed, index])
    levels = int(rng.integers(params.levels_min, params.levels_max + 1))
    sizes = [int(rng.integers(params.task_size_min, params.sizes_max + 1)) for _ in range(levels)]
    meta = {"set": "sweep", "seed": params.seed, "index": index}
    return random_stack(rng, params, params.n, sizes, False, meta, f"sweep-{params.n}-{params.seed}-{index}")


def sweep_set(params: SweepSetParameters | None = None, **overrides) -> ProblemSet:
    """The seeded sweep set; ``overrides`` replace fields of ``params``."""
    params = with_overrides(SweepSetParameters, params, overrides, "sweep")
    problems = [sweep_problem(params, i) for i in range(params.count)]
    return ProblemSet(name="sweep", problems=problems, generator={"generator": "sweep", **asdict(params)})
