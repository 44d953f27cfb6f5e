"""The ``lwr`` set: KUKA LWR IV states and the tasks of Sect. VII (docs/robots.md).

Each problem ``i`` draws from its own generator ``numpy.random.default_rng([seed, i])``, so
any single problem can be rebuilt from ``(seed, i)``; its state is kept in ``meta["q"]``
and ``meta["qdot"]``, its kind of state in ``meta["kind"]``.

- **State** (:func:`lwr_state`): inside the limits, some joints near a range limit or near
  their velocity limit.
- **Levels** (:func:`lwr_problem`): end-effector position (3 rows), elbow y (1 row, Sect.
  VII) and, in a share of the problems, self-motion damping (eq. 14), their desired
  accelerations from easily feasible to far beyond what the box allows.
- **Box**: eq. (7) with the paper's limits and ``T`` (``box="kinematic"``), or torque-shaped
  (``"torque-paper"``, ``"torque-guaranteed"``; :mod:`sns_vs_qp.robots.torque_box`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..bounds import SMALLEST, JointLimits
from ..errors import ProblemError
from ..problem import Problem
from ..robots.lwr4 import LWR4
from ..robots.state import BOXES, ELBOW_Y, POSITION, damping_task, frame_task, robot_problem
from ..tolerances import VALUE_LIMIT
from .io import ProblemSet
from .parameters import check_parameters, with_overrides


@dataclass(frozen=True)
class LWRSetParameters:
    """The generator's parameters, stored in the set file's header."""

    count: int = 1000
    seed: int = 0
    speed: float = 0.2  # |qdot_i| <= speed * V_max,i in an ordinary state
    share_near_limit: float = 0.25
    near_limit_margin: float = 0.05  # rad
    share_fast: float = 0.15
    magnitudes: tuple[float, ...] = (0.1, 0.3, 1.0, 3.0, 10.0, 30.0)  # m/s^2
    share_damping: float = 0.5
    k_d: float = 1000.0  # eq. (14), the paper's value
    box: str = "kinematic"
    T: float = 1e-3

    def __post_init__(self) -> None:
        check_parameters(self, "lwr", ("share_near_limit", "share_fast", "share_damping", "speed"))
        object.__setattr__(self, "magnitudes", tuple(float(a) for a in self.magnitudes))
        for name in ("near_limit_margin", "k_d"):
            value = getattr(self, name)
            if not value > 0:
                raise ProblemError(f"lwr set: {name} must be positive, got {value}")
        if not SMALLEST <= self.T <= VALUE_LIMIT:
            raise ProblemError(f"lwr set: T must be in [{SMALLEST:g}, {VALUE_LIMIT:g}] s, got {self.T}")
        if not self.magnitudes or min(self.magnitudes) <= 0:
            raise ProblemError(f"lwr set: magnitudes must be positive and not empty, got {self.magnitudes}")
        if self.box not in BOXES:
            raise ProblemError(f"lwr set: box must be one of {', '.join(BOXES)}, got {self.box!r}")


def lwr_state(
    params, limits: JointLimits, rng: np.random.Generator, unbounded: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, dict]:
    """A state ``(q, qdot)`` inside ``limits``, and what it is: ``{"kind": "plain" | "near-limit" |
    "fast", "near_limit": joints, "fast": joints}`` (0-based joint indices).

    ``q`` is uniform in the joint range and ``|qdot_i| <= speed * V_max,i``. In a share of the
    states 1 to 3 joints are near a range limit (within ``near_limit_margin``, a quarter of
    them exactly on it) and move towards it at up to 1.1 times the speed from which the
    acceleration limit can still stop them there (so about one in eleven cannot stop: the
    box then follows the rule of :func:`~sns_vs_qp.bounds.shape_bounds`); in another share 1
    to 3 joints move at 90-100 % of their velocity limit.

    Parameters
    ----------
    params : LWRSetParameters or alike
        Has the fields ``speed``, ``share_near_limit``, ``near_limit_margin`` and
        ``share_fast`` of :class:`LWRSetParameters`.
    limits : JointLimits
        The robot's limits (eq. 4).
    rng : numpy.random.Generator
        The problem's generator.
    unbounded : numpy.ndarray, optional
        (n,) bool, joints without a range bound (:class:`~sns_vs_qp.robots.robot.Robot`): they
        draw their angle in ``[-pi, pi]`` and are never near a limit.

    Returns
    -------
    q, qdot : numpy.ndarray
        The state.
    kind : dict
        ``{"kind": "plain" | "near-limit" | "fast", "near_limit": joints, "fast": joints}``
        (0-based joint indices).
    """
    n = limits.n
    free = np.zeros(n, dtype=bool) if unbounded is None else unbounded
    q = rng.uniform(np.where(free, -np.pi, limits.q_min), np.where(free, np.pi, limits.q_max))
    qdot = params.speed * limits.v_max * rng.uniform(-1.0, 1.0, n)
    kind: dict[str, str | list[int]] = {"kind": "plain", "near_limit": [], "fast": []}
    bounded = np.flatnonzero(~free)
    u = rng.random()
    if u < params.share_near_limit and bounded.size:
        joints = rng.choice(bounded, size=min(int(rng.integers(1, 4)), bounded.size), replace=False)
        for j in joints:
            up = rng.random() < 0.5
            gap = 0.0 if rng.random() < 0.25 else params.near_limit_margin * rng.random()
            q[j] = limits.q_max[j] - gap if up else limits.q_min[j] + gap
            stop = min(limits.v_max[j], 1.1 * np.sqrt(2.0 * limits.a_max[j] * gap))
            qdot[j] = (1.0 if up else -1.0) * stop * rng.random()
        kind.update(kind="near-limit", near_limit=sorted(int(j) for j in joints))
    elif u < params.share_near_limit + params.share_fast:
        joints = rng.choice(n, size=int(rng.integers(1, 4)), replace=False)
        qdot[joints] = np.where(rng.random(len(joints)) < 0.5, 1.0, -1.0) * limits.v_max[joints] * rng.uniform(
            0.9, 1.0, len(joints)
        )
        kind.update(kind="fast", fast=sorted(int(j) for j in joints))
    return q, qdot, kind


def lwr_problem(params: LWRSetParameters, index: int, robot: LWR4) -> Problem:
    """Problem ``index`` of the lwr set with ``params`` (independent of the others).

    The levels: end-effector position (3 rows), ``xdd_1 = a u`` with ``u`` a random unit
    vector; elbow y (1 row, Sect. VII), ``xdd_2 = a v`` with ``v`` uniform in [-1, 1]; in a
    share ``share_damping`` of the problems, self-motion damping ``xdd_3 = -k_d qdot`` (eq.
    14). The magnitude ``a`` [m/s^2] is drawn from ``magnitudes``, from easily feasible to far
    beyond what the box allows, so that some problems are feasible and some need scaling.

    Parameters
    ----------
    params : LWRSetParameters
        The set's parameters (its seed included).
    index : int
        The problem's index in the set.
    robot : LWR4
        The robot model.

    Returns
    -------
    Problem
        The problem, named ``lwr-<seed>-<index>``, its state in ``meta``.
    """
    rng = np.random.default_rng([params.seed, index])
    q, qdot, kind = lwr_state(params, robot.limits, rng)
    a = float(params.magnitudes[int(rng.integers(len(params.magnitudes)))])
    u = rng.standard_normal(3)
    tasks = [
        frame_task(robot, q, qdot, "ee", POSITION, a * u / np.linalg.norm(u), "ee"),
        frame_task(robot, q, qdot, "elbow", ELBOW_Y, [a * rng.uniform(-1.0, 1.0)], "elbow-y"),
    ]
    damping = bool(rng.random() < params.share_damping)
    if damping:
        tasks.append(damping_task(qdot, params.k_d))
    meta = {"set": "lwr", "robot": "kuka-lwr4", "seed": params.seed, "index": index, "magnitude": a,
            "damping": damping, **kind}
    return robot_problem(robot, q, qdot, tasks, params.box, params.T, name=f"lwr-{params.seed}-{index}", meta=meta)


def lwr_set(params: LWRSetParameters | None = None, **overrides) -> ProblemSet:
    """The seeded lwr set; ``overrides`` replace fields of ``params``."""
    params = with_overrides(LWRSetParameters, params, overrides, "lwr")
    robot = LWR4()
    problems = [lwr_problem(params, i, robot) for i in range(params.count)]
    generator = {"generator": "lwr", **asdict(params), "magnitudes": list(params.magnitudes)}
    return ProblemSet(name="lwr", problems=problems, generator=generator)
