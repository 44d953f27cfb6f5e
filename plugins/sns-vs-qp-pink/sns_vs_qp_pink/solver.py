"""pink's side of ``pink-weighted`` (the package's docstring): the level tasks, the box as a
pink limit, the stand-in configuration and the solve. Imported on the first solve, so that
listing the methods does not import pink or Pinocchio."""

from __future__ import annotations

import functools
import time

import numpy as np
import pink
import pinocchio as pin
from pink.exceptions import NoSolutionFound
from pink.limits import Limit
from pink.tasks import Task

from sns_vs_qp import Problem, Solution
from sns_vs_qp.methods.qp.answer import least_squares_answer
from sns_vs_qp.methods.qp.backends.types import Backend
from sns_vs_qp.methods.qp.unit_size import UnitProblem, nearest_to_zero

#: Options of a backend's row that its call through qpsolvers does not take, left out:
#: proxsuite's dense ``solve`` has no inner iteration cap and no infeasibility tolerances.
NOT_TAKEN = {"proxqp": frozenset({"max_iter_in", "eps_primal_inf", "eps_dual_inf"})}


class LevelTask(Task):
    """One level as a pink task: ``J x = -e`` with ``J``, ``e`` fixed matrices (gain 1).

    Parameters
    ----------
    J : (m, n) the level's rows in unit size.
    error : (m,) pink's error ``e = -b``, ``b`` the level's right-hand side in unit size.
    cost : ``sqrt(W_k)``, pink's cost of every row.
    """

    def __init__(self, J: np.ndarray, error: np.ndarray, cost: float) -> None:
        super().__init__(cost=cost, gain=1.0)
        self.J, self.error = J, error

    def compute_error(self, configuration: pink.Configuration) -> np.ndarray:
        """The fixed error ``e``."""
        return self.error

    def compute_jacobian(self, configuration: pink.Configuration) -> np.ndarray:
        """The fixed Jacobian ``J``."""
        return self.J

    def __repr__(self) -> str:
        return f"LevelTask(rows={len(self.J)}, cost={self.cost})"


class BoxLimit(Limit):
    """The box (eq. 7) in unit size as pink's inequalities ``[I; -I] x <= [upper; -lower]``.

    Parameters
    ----------
    lower, upper : (n,) the box of ``x``.
    """

    def __init__(self, lower: np.ndarray, upper: np.ndarray) -> None:
        eye = np.eye(len(lower))
        self.G, self.h = np.vstack((eye, -eye)), np.concatenate((upper, -lower))

    def compute_qp_inequalities(self, configuration: pink.Configuration, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """``(G, h)``, the same at every configuration and ``dt``."""
        return self.G, self.h


@functools.cache
def stand_in(n: int) -> pink.Configuration:
    """The configuration of a chain of ``n`` prismatic joints (along x) at 0: its tangent
    space is ``R^n``, that of the unit-size command (module docstring).

    Parameters
    ----------
    n : the number of free joints.

    Returns
    -------
    pink.Configuration
        Cached per ``n``; pink's solve reads it and never changes it.
    """
    model = pin.Model()
    parent = 0
    for j in range(n):
        parent = model.addJoint(parent, pin.JointModelPX(), pin.SE3.Identity(), f"joint{j}")
    return pink.Configuration(model, model.createData(), pin.neutral(model))


def solve(problem: Problem, spec: Backend, W: np.ndarray, damping: float, time_limit: float) -> Solution:
    """``pink-weighted``'s solve (:func:`sns_vs_qp_pink.solve_pink_weighted`) with the backend's row
    ``spec``, the normalised weights ``W`` (level_weights), ``damping`` and ``time_limit``, checked."""
    backend = spec.name
    start = time.perf_counter()
    unit = UnitProblem(problem)
    roots = np.sqrt(W).tolist()  # W is normalised to largest 1 (level_weights)
    tasks = [LevelTask(J, -b, r) for r, (J, b) in zip(roots, map(unit.least_squares_rows, problem.tasks))]
    limit = BoxLimit(unit.lower, unit.upper)
    options = {k: v for k, v in spec.options(time_limit).items() if k not in NOT_TAKEN.get(backend, ())}
    built = time.perf_counter() - start
    configuration = stand_in(unit.size)
    start = time.perf_counter()
    status, raw = "optimal", ""
    try:
        x = pink.solve_ik(configuration, tasks, 1.0, backend, damping=damping, limits=[limit], **options) \
            if unit.size else np.zeros(0)
    except NoSolutionFound as exc:
        status, raw, x = "failed", str(exc), nearest_to_zero(unit)
    solve_time = time.perf_counter() - start
    qdd = unit.command(unit.into_box(x)[0])
    scales, answer = least_squares_answer(problem, qdd, [status == "optimal"] * problem.levels, [status])
    return Solution(
        qdd=qdd,
        scales=scales,
        status=answer,
        method=f"pink-weighted[{backend}]",
        solve_time=solve_time,
        extras={"backend": backend, "weights": W.tolist(), "damping": damping, "raw_status": raw,
                "build_time": built, "fixed_joints": unit.fixed_joints},
    )
