"""``pink-weighted``: qp-weighted's QP solved by pink's ``solve_ik`` (docs/methods.md).

A cross-check of ``qp-weighted`` through a library practitioners use: the same problem in unit
size (methods/qp/unit_size.py: ``x = qdd / B`` over the free joints, level ``k``'s rows
``J_k x = b_k`` divided by its size ``c_k``) as pink tasks of Jacobian ``J_k`` and error
``-b_k``, gain 1, cost ``sqrt(W_k)``, the box as pink's only limit, ``dt = 1`` and pink's
damping the damping of ``|x|^2``, so that pink's objective is

    1/2 (sum_k W_k |J_k qdd + drift_k - xdd_k|^2 / c_k^2 + damping |qdd|^2 / B^2)

(the Hessian ``damping I + sum_k W_k J_k^T J_k``, pink's ``build_ik``). The configuration is a
stand-in: a chain of prismatic joints, one per free joint, whose tangent space is that of
``x``; pink reads nothing else of it, as the tasks carry their Jacobians.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Sequence

import numpy as np
import pink
import pinocchio as pin
from pink.exceptions import NoSolutionFound
from pink.limits import Limit
from pink.tasks import Task

from sns_vs_qp import Problem, Solution, register
from sns_vs_qp.errors import MethodError
from sns_vs_qp.methods.qp.answer import least_squares_answer
from sns_vs_qp.methods.qp.backends import check_backend, check_time_limit, installed_backends
from sns_vs_qp.methods.qp.unit_size import UnitProblem, nearest_to_zero
from sns_vs_qp.methods.qp.weighted import DEFAULT_RATIO, level_weights
from sns_vs_qp.tolerances import QP_ACCURACY, QP_TIME_LIMIT, WEIGHTED_DAMPING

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


@register("pink-weighted", aim="none", keeps_box=True, accuracy=QP_ACCURACY, prepare=installed_backends)
def solve_pink_weighted(
    problem: Problem,
    backend: str = "quadprog",
    ratio: float = DEFAULT_RATIO,
    weights: Sequence[float] | None = None,
    damping: float = WEIGHTED_DAMPING,
    time_limit: float = QP_TIME_LIMIT,
) -> Solution:
    r"""qp-weighted's QP (methods/qp/weighted.py) through pink's ``solve_ik`` (module docstring).

    .. math::

        \min_{lower \le \ddot q \le upper} \sum_k W_k \frac{|J_k \ddot q + \dot J_k \dot q
        - \ddot x_k|^2}{c_k^2} + damping \frac{|\ddot q|^2}{B^2}

    (eq. 1 as a cost, eq. 7 as bounds). ``scales`` and the status are qp-weighted's
    (answer.least_squares_answer); ``failed`` when pink finds no solution.

    Parameters
    ----------
    backend : pink's ``solver``, one of
        :data:`~sns_vs_qp.methods.qp.backends.table.BACKENDS`, given the accuracy options, the
        fixed options and the time limit of its row as qp-weighted gives them (but those of
        :data:`NOT_TAKEN`); default quadprog.
    ratio : ``W_k = ratio^-(k-1)``, at least 1; default ``DEFAULT_RATIO`` (qp-weighted's).
    weights : one weight per level, each > 0, instead of ``ratio``; normalised to largest 1.
    damping : > 0, pink's ``damping``, the weight of ``|x|^2`` in unit size; default
        ``WEIGHTED_DAMPING`` (qp-weighted's).
    time_limit : seconds of the backend solve, for the backends that have a time limit.

    Returns
    -------
    Solution
        ``solve_time``: pink's build and solve (``extras["build_time"]``: the unit-size rows).
    """
    spec = check_backend(backend)
    check_time_limit(time_limit)
    if not damping > 0.0:
        raise MethodError(f"damping: must be > 0 (a unique answer), got {damping}")
    W = level_weights(problem.levels, ratio, weights)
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
