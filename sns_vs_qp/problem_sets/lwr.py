"""The ``lwr`` set: KUKA LWR IV states and the tasks of Sect. VII (docs/robots.md).

Each problem ``i`` draws from its own generator ``numpy.random.default_rng([seed, i])``, so
any single problem can be rebuilt from ``(seed, i)``; its state is kept in ``meta["q"]``
and ``meta["qdot"]``, its kind of state in ``meta["kind"]``.

- **State** (:func:`lwr_state`): inside the limits, some joints near a range limit or near
  their velocity limit.
- **Levels** (:func:`lwr_problem`): end-effector position (3 rows), elbow y (1 row, Sect.
  VII) and, in a share of the problems, self-motion damping (eq. 14), their desired
  accelerations from easily feasible to far beyond what the box allows.
- **Box**: eq. (7) with the paper's limits and ``T`` (``box="kinematic"``), torque-shaped
  (``"torque-paper"``, ``"torque-guaranteed"``; :mod:`sns_vs_qp.robots.torque_box`), or the
  kinematic box with the exact torque rows and an inner box (``"torque-exact"``, the
  ``lwr-torque`` set's, :func:`lwr_torque_set`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import ClassVar

import numpy as np

from ..bounds import SMALLEST, JointLimits
from ..errors import ProblemError
from ..problem import Problem
from ..robots.lwr4 import LWR4
from ..robots.robot import Robot, stronger_robot
from ..robots.state import BOXES, ELBOW_Y, POSITION, damping_task, frame_task, robot_problem, state_box, torque_rows
from ..tolerances import VALUE_LIMIT
from .io import ProblemSet
from .parameters import check_parameters, with_overrides

#: The most states one problem draws (:func:`~sns_vs_qp.problem_sets.lwr.draw_state`) before its generator gives up.
MAX_DRAWS = 100


@dataclass(frozen=True)
class LWRSetParameters:
    """The generator's parameters, stored in the set file's header."""

    #: The set's name: in its problems' names and ``meta``, and in errors.
    SET_NAME: ClassVar[str] = "lwr"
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


@dataclass(frozen=True)
class LWRTorqueSetParameters(LWRSetParameters):
    """The lwr-torque generator's parameters (:func:`lwr_torque_set`): the lwr set's, with the
    box ``"torque-exact"`` and the acceleration limits ``A_min, A_max`` times ``a_max_factor``."""

    SET_NAME: ClassVar[str] = "lwr-torque"
    box: str = "torque-exact"
    a_max_factor: float = 30.0  # 9000 deg/s^2: the torque rows, not A_max, bound the box (lwr_torque_set)

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 0 < self.a_max_factor <= VALUE_LIMIT:
            raise ProblemError(f"lwr-torque set: a_max_factor must be positive, at most {VALUE_LIMIT:g}, "
                               f"got {self.a_max_factor}")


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


def draw_state(params, robot, rng: np.random.Generator, limits: JointLimits | None = None,
               unbounded: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, dict]:
    """:func:`lwr_state` within ``limits``, drawn again while its inner box is empty.

    With ``params.box == "torque-exact"`` a state whose inner box
    (:func:`~sns_vs_qp.robots.state.torque_rows`: the guaranteed torque box within the
    kinematic box) is empty at a joint is drawn again from ``rng``, at most :data:`MAX_DRAWS`
    times (then ProblemError); with any other box the first state is kept.

    Parameters
    ----------
    params : LWRSetParameters or alike
        The fields of :func:`lwr_state`, ``box`` and ``T``.
    robot : Robot
        The robot; its limits shape the box.
    rng : numpy.random.Generator
        The problem's generator.
    limits : JointLimits, optional
        The limits the state is drawn within; by default the robot's.
    unbounded : numpy.ndarray, optional
        As for :func:`lwr_state`.

    Returns
    -------
    q, qdot, kind
        As :func:`lwr_state` returns them; with ``box="torque-exact"`` ``kind`` also holds
        ``redraws``, how many states were drawn again.
    """
    limits = robot.limits if limits is None else limits
    for redraws in range(MAX_DRAWS):
        q, qdot, kind = lwr_state(params, limits, rng, unbounded)
        if params.box != "torque-exact":
            return q, qdot, kind
        rows = torque_rows(robot, q, qdot, *state_box(robot, q, qdot, params.box, params.T))
        if np.all(rows["inner_lower"] <= rows["inner_upper"]):
            return q, qdot, {**kind, "redraws": redraws}
    raise ProblemError(f"box 'torque-exact': none of {MAX_DRAWS} states of the {robot.label} has an inner box "
                       "(the guaranteed torque box misses the kinematic box at a joint)")


def lwr_problem(params: LWRSetParameters, index: int, robot: Robot, limits: JointLimits | None = None) -> Problem:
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
    robot : Robot
        The robot model; its limits shape the box.
    limits : JointLimits, optional
        The limits the state is drawn within (:func:`~sns_vs_qp.problem_sets.lwr.draw_state`); by default the robot's.

    Returns
    -------
    Problem
        The problem, named ``<set>-<seed>-<index>`` (``params.SET_NAME``), its state in
        ``meta`` (with ``box="torque-exact"`` also ``redraws``, :func:`~sns_vs_qp.problem_sets.lwr.draw_state`).
    """
    rng = np.random.default_rng([params.seed, index])
    q, qdot, kind = draw_state(params, robot, rng, limits)
    a = float(params.magnitudes[int(rng.integers(len(params.magnitudes)))])
    u = rng.standard_normal(3)
    tasks = [
        frame_task(robot, q, qdot, "ee", POSITION, a * u / np.linalg.norm(u), "ee"),
        frame_task(robot, q, qdot, "elbow", ELBOW_Y, [a * rng.uniform(-1.0, 1.0)], "elbow-y"),
    ]
    damping = bool(rng.random() < params.share_damping)
    if damping:
        tasks.append(damping_task(qdot, params.k_d))
    meta = {"set": params.SET_NAME, "robot": "kuka-lwr4", "seed": params.seed, "index": index, "magnitude": a,
            "damping": damping, **kind}
    return robot_problem(robot, q, qdot, tasks, params.box, params.T, name=f"{params.SET_NAME}-{params.seed}-{index}",
                         meta=meta)


def lwr_set(params: LWRSetParameters | None = None, **overrides) -> ProblemSet:
    """The seeded lwr set; ``overrides`` replace fields of ``params``."""
    params = with_overrides(LWRSetParameters, params, overrides, "lwr")
    robot = LWR4()
    return _problem_set(params, [lwr_problem(params, i, robot) for i in range(params.count)])


def lwr_torque_set(params: LWRTorqueSetParameters | None = None, **overrides) -> ProblemSet:
    """The seeded lwr-torque set: the lwr set's states and tasks with the exact torque rows.

    Problem ``i`` draws the lwr set's state (within the paper's limits) and levels; its box is
    eqs. (5)-(7) with ``A_max`` times ``a_max_factor``, its rows ``|M qdd + n| <= T_max`` and its
    inner box the guaranteed torque box within the box (``box="torque-exact"``,
    :func:`~sns_vs_qp.robots.state.torque_rows`); a state whose inner box is empty is drawn
    again (:func:`~sns_vs_qp.problem_sets.lwr.draw_state`). ``overrides`` replace fields of ``params``.
    A_max x 30: the torque rows cut the box on 1.00 of 1,200 problems (seeds 0-2); 0.0066 of states redrawn.
    """
    params = with_overrides(LWRTorqueSetParameters, params, overrides, "lwr-torque")
    paper = LWR4()
    robot = stronger_robot(paper, params.a_max_factor)
    return _problem_set(params, [lwr_problem(params, i, robot, paper.limits) for i in range(params.count)])


def _problem_set(params: LWRSetParameters, problems: list[Problem]) -> ProblemSet:
    """The set of ``problems`` made with ``params``, its header the parameters."""
    generator = {"generator": params.SET_NAME, **asdict(params), "magnitudes": list(params.magnitudes)}
    return ProblemSet(name=params.SET_NAME, problems=problems, generator=generator)
