"""The ``hard`` set: seeded stacks built to be hard for every method (docs/robots.md).

Each problem ``i`` draws from its own generator ``numpy.random.default_rng([seed, i])``, so any
single problem can be rebuilt from ``(seed, i)``; its category is ``meta["kind"]``, one of
:data:`KINDS`, drawn with equal shares (:func:`hard_problem` says what each one makes). The
rest follows the ``random`` set (:mod:`~sns_vs_qp.problem_sets.random`): n from 3 to 12, 2 to
4 levels, boxes of width 0.5 to 5, half of the stacks feasible at a known scale, half
conflicting, a share with a drift.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..errors import ProblemError
from ..problem import Problem, Task
from .io import ProblemSet
from .parameters import check_parameters, with_overrides

#: The categories of the set, in the order of their shares.
KINDS = ("ill-conditioned", "rank-deficient", "duplicated-rows", "conflicting", "zero-width", "box-without-zero",
         "huge", "tiny-task")


@dataclass(frozen=True)
class HardSetParameters:
    """The generator's parameters, stored in the set file's header."""

    count: int = 1000
    seed: int = 0
    n_min: int = 3
    n_max: int = 12
    levels_max: int = 4
    box_width_min: float = 0.5
    box_width_max: float = 5.0
    sigma_min: float = 1e-12
    xdd_max: float = 1e6
    share_feasible: float = 0.5

    def __post_init__(self) -> None:
        check_parameters(self, "hard", ("share_feasible",))
        if not 2 <= self.n_min <= self.n_max:
            raise ProblemError(f"hard set: need 2 <= n_min <= n_max, got {self.n_min}, {self.n_max}")
        if self.levels_max < 2:
            raise ProblemError(f"hard set: levels_max must be >= 2, got {self.levels_max}")
        if not 0.0 < self.sigma_min < 1.0:
            raise ProblemError(f"hard set: sigma_min must be in (0, 1), got {self.sigma_min}")
        if not self.xdd_max >= 1e3:
            raise ProblemError(f"hard set: xdd_max must be >= 1e3, got {self.xdd_max}")


def _orthonormal(rng: np.random.Generator, size: int) -> np.ndarray:
    q, r = np.linalg.qr(rng.standard_normal((size, size)))
    return q * np.sign(np.diag(r))


def _jacobians(kind: str, sizes: list[int], n: int, params: HardSetParameters, rng) -> list[np.ndarray]:
    """The levels' Jacobians of a problem of category ``kind``."""
    Js = [rng.standard_normal((m, n)) for m in sizes]
    if kind == "ill-conditioned":
        for k, m in enumerate(sizes):
            sigma = np.sort(10.0 ** rng.uniform(np.log10(params.sigma_min), 0.0, m))[::-1]
            sigma[0] = 1.0
            Js[k] = (_orthonormal(rng, m) * sigma) @ _orthonormal(rng, n)[:m]
    elif kind == "rank-deficient":
        for k, m in enumerate(sizes):
            if m > 1 or rng.random() < 0.5:
                rank = int(rng.integers(0, m)) if m > 1 else 0
                Js[k] = rng.standard_normal((m, rank)) @ rng.standard_normal((rank, n))
    elif kind == "duplicated-rows":
        for k, m in enumerate(sizes):
            rows = np.vstack(Js[: k + 1])
            if m > 1 or k > 0:
                Js[k][-1] = rows[int(rng.integers(0, len(rows) - 1))] * rng.choice([1.0, -1.0, 2.0])
    elif kind == "conflicting" and len(sizes) > 1:
        shared = min(sizes[0], sizes[1])
        Js[1][:shared] = Js[0][:shared]
    elif kind == "tiny-task":
        k = int(rng.integers(0, len(sizes)))
        Js[k] = np.zeros((sizes[k], n)) if rng.random() < 0.5 else 1e-9 * Js[k] / np.linalg.norm(Js[k], 2)
    return Js


def _box(kind: str, n: int, params: HardSetParameters, rng) -> tuple[np.ndarray, np.ndarray]:
    width = rng.uniform(params.box_width_min, params.box_width_max)
    lower = -width * rng.uniform(0.5, 1.5, n)
    upper = width * rng.uniform(0.5, 1.5, n)
    if kind == "zero-width":
        joints = np.ones(n, dtype=bool) if rng.random() < 0.25 else rng.random(n) < 0.5
        point = rng.uniform(lower, upper)
        lower, upper = np.where(joints, point, lower), np.where(joints, point, upper)
    elif kind == "box-without-zero":
        joints = rng.random(n) < 0.5
        joints[int(rng.integers(0, n))] = True
        shift = np.where(rng.random(n) < 0.5, upper - lower, lower - upper) * rng.uniform(0.6, 1.5, n)
        lower, upper = lower + np.where(joints, shift, 0.0), upper + np.where(joints, shift, 0.0)
    return lower, upper


def hard_problem(params: HardSetParameters, index: int) -> Problem:
    """Problem ``index`` of the hard set with ``params`` (independent of the others).

    Its category, drawn first, makes:

    - ``ill-conditioned``: every Jacobian ``U diag(sigma) V^T`` with singular values spread
      log-uniformly from 1 down to ``sigma_min``;
    - ``rank-deficient``: Jacobians of rank below their row count (``A B`` with a short inner
      dimension), their ``xdd`` in their range or not;
    - ``duplicated-rows``: a level whose rows repeat one of its own rows or a row of a level above;
    - ``conflicting``: a lower level asks the opposite of a higher one on the rows they share;
    - ``zero-width``: boxes of width 0 (``lower = upper``) on some joints, on all of them in a
      quarter of these problems;
    - ``box-without-zero``: boxes that do not hold 0 (``lower > 0`` or ``upper < 0``) on some joints;
    - ``huge``: desired accelerations of magnitude ``10^3`` to ``xdd_max``;
    - ``tiny-task``: a level whose Jacobian is 0 or of norm 1e-9 while its ``xdd`` is not.

    Parameters
    ----------
    params : HardSetParameters
        The set's parameters (its seed included).
    index : int
        The problem's index in the set.

    Returns
    -------
    Problem
        The problem, named ``hard-<seed>-<index>``, its category in ``meta["kind"]``.
    """
    rng = np.random.default_rng([params.seed, index])
    kind = KINDS[int(rng.integers(0, len(KINDS)))]
    n = int(rng.integers(params.n_min, params.n_max + 1))
    levels = int(rng.integers(2, min(params.levels_max, n) + 1))
    m_max = max(1, n // levels)
    sizes = [int(rng.integers(1, m_max + 1)) for _ in range(levels)]
    Js = _jacobians(kind, sizes, n, params, rng)
    lower, upper = _box(kind, n, params, rng)
    width = float(np.mean(upper - lower)) or 1.0
    drifts = [width * rng.standard_normal(m) if rng.random() < 0.3 else np.zeros(m) for m in sizes]

    meta = {"set": "hard", "seed": params.seed, "index": index, "kind": kind}
    if rng.random() < params.share_feasible:
        s_min = 1.0 if rng.random() < 0.3 else float(rng.uniform(0.2, 1.0))
        qdd_star = rng.uniform(lower, upper)
        xdds = [(J @ qdd_star + d) / s_min for J, d in zip(Js, drifts)]
        meta.update(feasible=True, s_min=s_min)
    else:
        xdds = [4.0 * width * (J @ rng.standard_normal(n)) for J in Js]
        meta.update(feasible=False)
    if kind == "conflicting":
        shared = min(sizes[0], sizes[1])
        xdds[1][:shared] = -xdds[0][:shared] - 2.0 * drifts[0][:shared] + drifts[1][:shared]
    elif kind == "huge":
        for k, xdd in enumerate(xdds):
            size = 10.0 ** rng.uniform(3.0, np.log10(params.xdd_max))
            norm = np.linalg.norm(xdd)
            xdds[k] = size * (xdd / norm if norm > 0.0 else rng.standard_normal(len(xdd)) / np.sqrt(len(xdd)))
    elif kind in ("rank-deficient", "tiny-task"):
        for k, xdd in enumerate(xdds):
            if np.linalg.norm(xdd) < 1e-6 or rng.random() < 0.5:  # a desire the Jacobian cannot follow
                xdds[k] = xdd + width * rng.standard_normal(len(xdd))
    tasks = tuple(Task(J=J, xdd=x, drift=d, name=f"task{k + 1}") for k, (J, x, d) in enumerate(zip(Js, xdds, drifts)))
    return Problem(tasks=tasks, lower=lower, upper=upper, name=f"hard-{params.seed}-{index}", meta=meta)


def hard_set(params: HardSetParameters | None = None, **overrides) -> ProblemSet:
    """The seeded hard set; ``overrides`` replace fields of ``params``."""
    params = with_overrides(HardSetParameters, params, overrides, "hard")
    problems = [hard_problem(params, i) for i in range(params.count)]
    return ProblemSet(name="hard", problems=problems, generator={"generator": "hard", **asdict(params)})
