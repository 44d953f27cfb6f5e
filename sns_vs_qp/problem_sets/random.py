"""The ``random`` set: seeded problems over n, level sizes and box width.

Each problem ``i`` draws from its own generator ``numpy.random.default_rng([seed, i])``,
so any single problem can be rebuilt from ``(seed, i)``. Kinds (in ``meta["kind"]``):

- ``feasible``: a command ``qdd*`` drawn inside the box and every level set to
  ``xdd_k = (J_k qdd* + drift_k) / s_min``: the stack is feasible at the known common
  scale ``s_min`` (``meta["s_min"]``; 1 for some problems, so exactly feasible);
- ``conflicting``: desired accelerations several times larger than the box allows.

A share of the problems has a drift ``Jdot qdot``, a share ends with a
configuration-space level (``J = I``, eq. 11), and a share has a box that does not hold 0.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..errors import ProblemError
from ..problem import Problem, Task
from .io import ProblemSet
from .parameters import check_parameters, with_overrides


@dataclass(frozen=True)
class RandomSetParameters:
    """The generator's parameters, stored in the set file's header."""

    count: int = 1000
    seed: int = 0
    n_min: int = 3
    n_max: int = 12
    levels_max: int = 4
    box_width_min: float = 0.5
    box_width_max: float = 5.0
    share_feasible: float = 0.5
    share_exact: float = 0.3  # of the feasible ones, s_min = 1
    share_drift: float = 0.3
    share_configuration_space: float = 0.1
    share_offset_box: float = 0.05
    conflict_factor: float = 4.0

    def __post_init__(self) -> None:
        check_parameters(self, "random", ("share_feasible", "share_exact", "share_drift", "share_configuration_space",
                                          "share_offset_box"))
        if not 1 <= self.n_min <= self.n_max:
            raise ProblemError(f"random set: need 1 <= n_min <= n_max, got {self.n_min}, {self.n_max}")
        if self.levels_max < 1:
            raise ProblemError(f"random set: levels_max must be >= 1, got {self.levels_max}")


def random_problem(params: RandomSetParameters, index: int) -> Problem:
    """Problem ``index`` of the random set with ``params`` (independent of the others)."""
    rng = np.random.default_rng([params.seed, index])
    n = int(rng.integers(params.n_min, params.n_max + 1))
    levels = int(rng.integers(1, min(params.levels_max, n) + 1))
    cs_last = levels > 1 and rng.random() < params.share_configuration_space
    task_levels = levels - 1 if cs_last else levels
    m_max = max(1, (n - 1) // task_levels)
    sizes = [int(rng.integers(1, m_max + 1)) for _ in range(task_levels)]
    return random_stack(rng, params, n, sizes, cs_last, {"set": "random", "seed": params.seed, "index": index},
                        f"random-{params.seed}-{index}")


def random_stack(rng: np.random.Generator, params, n: int, sizes: list[int], cs_last: bool, meta: dict,
                 name: str) -> Problem:
    """A stack of Gaussian Jacobians of rows ``sizes`` on ``n`` joints (and a last
    configuration-space level when ``cs_last``), drawn from ``rng`` as the module docstring
    says: the box, the drift, then the desired accelerations, feasible at a known scale or
    conflicting. ``params`` gives ``box_width_min``, ``box_width_max``, ``share_offset_box``,
    ``share_drift``, ``share_feasible``, ``share_exact`` and ``conflict_factor``; ``meta``
    gets ``drift``, ``kind`` (and ``s_min``)."""
    width = rng.uniform(params.box_width_min, params.box_width_max)
    lower = -width * rng.uniform(0.5, 1.5, n)
    upper = width * rng.uniform(0.5, 1.5, n)
    if rng.random() < params.share_offset_box:
        shift = rng.uniform(-1.0, 1.0, n) * 1.2 * np.minimum(-lower, upper)
        lower, upper = lower + shift, upper + shift

    Js = [rng.standard_normal((m, n)) for m in sizes]
    if cs_last:
        Js.append(np.eye(n))
    with_drift = rng.random() < params.share_drift
    drifts = [width * rng.standard_normal(len(J)) if with_drift else np.zeros(len(J)) for J in Js]
    if cs_last:
        drifts[-1] = np.zeros(n)

    meta = {**meta, "drift": with_drift}
    if rng.random() < params.share_feasible:
        s_min = 1.0 if rng.random() < params.share_exact else float(rng.uniform(0.2, 1.0))
        qdd_star = rng.uniform(lower, upper)
        xdds = [(J @ qdd_star + d) / s_min for J, d in zip(Js, drifts)]
        meta.update(kind="feasible", s_min=s_min)
    else:
        xdds = [params.conflict_factor * width * (J @ rng.standard_normal(n)) for J in Js]
        meta.update(kind="conflicting")
    names = [f"task{k + 1}" for k in range(len(sizes))] + (["configuration"] if cs_last else [])
    tasks = tuple(Task(J=J, xdd=x, drift=d, name=nm) for J, x, d, nm in zip(Js, xdds, drifts, names))
    return Problem(tasks=tasks, lower=lower, upper=upper, name=name, meta=meta)


def random_set(params: RandomSetParameters | None = None, **overrides) -> ProblemSet:
    """The seeded random set; ``overrides`` replace fields of ``params``."""
    params = with_overrides(RandomSetParameters, params, overrides, "random")
    problems = [random_problem(params, i) for i in range(params.count)]
    return ProblemSet(name="random", problems=problems, generator={"generator": "random", **asdict(params)})
