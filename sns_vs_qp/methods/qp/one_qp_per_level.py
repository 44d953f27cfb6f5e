"""The hierarchies whose every level is one QP on a backend: ``qp-cascade`` and ``qp-lexls``.

A :class:`LevelForm` says what the two differ in (the level's own variables, their cost
and bounds); :func:`solve_one_qp_per_level` builds each level's QP (level_qp.py), solves
it with the backend and runs the level loop (level_loop.py) over the outcomes.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ...problem import Problem
from ...solution import NO_COMMAND, Solution
from .backends import check_backend, check_time_limit, solve_level_qp
from .certificates import proved_infeasible
from .frozen import Frozen, pinned_joints
from .level_loop import (
    LevelOutcome,
    kept_object,
    level_info,
    previous_solution,
    solve_hierarchy,
    solved_before,
    warm_guess,
)
from .level_qp import level_qp
from .unit_size import Level, UnitProblem


@dataclass(frozen=True)
class LevelForm:
    """A one-QP-per-level formulation: what the cascade and the least squares differ in.

    ``build(level) -> (rhs, weight, E, P_v, q_v, v_lower, v_upper)`` for
    :func:`~sns_vs_qp.methods.qp.level_qp.level_qp`; ``guess(level, x, scale) -> v`` the warm
    start of the level's own variables from a previous unit-size command ``x`` and scale.
    """

    build: Callable[[Level], tuple]
    guess: Callable[[Level, np.ndarray, float], np.ndarray]


def solve_one_qp_per_level(
    problem: Problem,
    form: LevelForm,
    backend: str,
    time_limit: float,
    warm_start: Solution | None,
    method: str,
    least_squares: bool = False,
) -> Solution:
    """The hierarchy where each level is one QP of ``form``, solved by ``backend``, a level
    warm-started from ``warm_start`` where that answer solved it (level_loop.solved_before;
    ``extras["levels"][k]["warm_start"]``); such a level, on a backend that keeps its
    object, solves in the one ``warm_start`` kept for it (level_loop.kept_object;
    ``extras["levels"][k]["kept"]``)."""
    spec = check_backend(backend)
    check_time_limit(time_limit)
    previous = previous_solution(problem, warm_start)
    unit = UnitProblem(problem)
    x_previous = None if previous is None or not spec.warm_start else unit.unit(previous.qdd)

    def solve_level(k: int, level: Level, frozen: Frozen) -> LevelOutcome:
        start = time.perf_counter()
        qp = level_qp(level, frozen, *form.build(level))
        guess = None
        if x_previous is not None and solved_before(previous, k):
            assert previous is not None  # x_previous is its command
            guess = warm_guess(frozen, x_previous, form.guess(level, x_previous, previous.scales[k]))
        kept = kept_object(previous, k, guess is not None) if spec.keeps else None
        built = time.perf_counter() - start
        result = solve_level_qp(qp, backend, time_limit, guess, kept)
        if result.status in NO_COMMAND and proved_infeasible(qp, result):
            result.status = "infeasible"
        info = {**level_info(result, backend), "warm_start": guess is not None}
        if kept is not None:
            info["kept"] = kept
        outcome = LevelOutcome(result.status, solve_time=result.solve_time, build_time=built + result.build_time,
                               info=info)
        if result.status == "optimal":
            assert result.x is not None  # an optimal result has its x (BackendResult)
            outcome.x = frozen.to_x(result.x[: frozen.dimension])
            if k + 1 < problem.levels:  # the last level freezes nothing
                outcome.pinned = pinned_joints(result, frozen)
        return outcome

    extras = {"backend": backend, "warm_start": x_previous is not None}
    return solve_hierarchy(unit, solve_level, method, extras, least_squares)
