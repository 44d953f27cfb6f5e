"""The ``robot`` set: states of any robot and a named task stack (docs/robots.md).

The robot is a name of :func:`~sns_vs_qp.robots.load_robot` (``panda``, ``talos``,
``chain-28``, a URDF path, ...), the stack one of :data:`~sns_vs_qp.robots.stacks.STACKS`
that fits it (by default the one of its kind, :data:`~sns_vs_qp.robots.stacks.DEFAULT_STACKS`).
Each problem ``i`` draws from its own generator ``numpy.random.default_rng([seed, i])``, so
any single problem can be rebuilt from ``(seed, i)``; its state is kept in ``meta["q"]`` and
``meta["qdot"]``. The state is drawn as the lwr set's
(:func:`~sns_vs_qp.problem_sets.lwr.lwr_state`), the levels' desired accelerations as
:func:`robot_set_problem` says, and the box is eq. (7) from the robot's limits
(``box="kinematic"``), torque-shaped, or with the robot's exact torque rows and an inner box
(``"torque-exact"``, :func:`~sns_vs_qp.robots.state.torque_rows`; its states drawn as
:func:`~sns_vs_qp.problem_sets.lwr.draw_state` says).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..bounds import SMALLEST
from ..errors import ProblemError
from ..problem import Problem
from ..robots import load_robot
from ..robots.stacks import DEFAULT_STACKS, STACKS, posture_acceleration, stack_levels, stack_tasks
from ..robots.state import BOXES, check_torque_limits, robot_problem
from ..tolerances import VALUE_LIMIT
from .io import ProblemSet
from .lwr import draw_state
from .parameters import check_parameters, with_overrides


@dataclass(frozen=True)
class RobotSetParameters:
    """The generator's parameters, stored in the set file's header. ``stack=""``: the robot's default."""

    count: int = 1000
    seed: int = 0
    robot: str = "panda"
    stack: str = ""
    speed: float = 0.2  # |qdot_i| <= speed * V_max,i in an ordinary state
    share_near_limit: float = 0.25
    near_limit_margin: float = 0.05  # rad
    share_fast: float = 0.15
    magnitudes: tuple[float, ...] = (0.1, 0.3, 1.0, 3.0, 10.0, 30.0)  # m/s^2 or rad/s^2
    k_p: float = 25.0  # posture: 1/s^2
    k_d: float = 10.0  # posture: 1/s
    box: str = "kinematic"
    T: float = 1e-3

    def __post_init__(self) -> None:
        check_parameters(self, "robot", ("share_near_limit", "share_fast", "speed"))
        object.__setattr__(self, "magnitudes", tuple(float(a) for a in self.magnitudes))
        for name in ("near_limit_margin", "k_p", "k_d"):
            value = getattr(self, name)
            if not 0 < value <= VALUE_LIMIT:
                raise ProblemError(f"robot set: {name} must be positive, at most {VALUE_LIMIT:g}, got {value}")
        if not SMALLEST <= self.T <= VALUE_LIMIT:
            raise ProblemError(f"robot set: T must be in [{SMALLEST:g}, {VALUE_LIMIT:g}] s, got {self.T}")
        if not self.magnitudes or not 0 < min(self.magnitudes) <= max(self.magnitudes) <= VALUE_LIMIT:
            raise ProblemError(f"robot set: magnitudes must be positive and not empty, got {self.magnitudes}")
        if self.box not in BOXES:
            raise ProblemError(f"robot set: box must be one of {', '.join(BOXES)}, got {self.box!r}")
        if self.stack and self.stack not in STACKS:
            raise ProblemError(f"robot set: unknown stack {self.stack!r}; one of {', '.join(STACKS)}")
        if not self.robot:
            raise ProblemError("robot set: robot must be a robot name or a URDF path, got ''")


def robot_set_problem(params: RobotSetParameters, index: int, robot, stack: str, set_name: str = "robot") -> Problem:
    """Problem ``index`` of the robot set with ``params`` on ``robot`` (independent of the others).

    The state is the lwr set's (:func:`~sns_vs_qp.problem_sets.lwr.draw_state`; a joint without
    a range draws its angle in ``[-pi, pi]``). A frame or centre-of-mass level wants ``a u`` per
    frame (3 rows: ``u`` a random unit vector, in m/s^2 for a position, rad/s^2 for an
    orientation), ``a`` drawn once per problem from ``magnitudes``; a held level (the feet)
    wants ``-k_d J qdot``, its velocity damped; the posture level ``k_p (q_ref - q) - k_d qdot``
    (:func:`~sns_vs_qp.robots.stacks.posture_acceleration`).

    Parameters
    ----------
    params : RobotSetParameters
        The set's parameters (its seed included).
    index : int
        The problem's index in the set.
    robot : Robot
        The robot, loaded once for the set.
    stack : str
        A stack of :data:`~sns_vs_qp.robots.stacks.STACKS` that fits the robot.
    set_name : str
        The set's name, in the problem's name ``<set_name>-<seed>-<index>`` and ``meta``.

    Returns
    -------
    Problem
        The problem, its state in ``meta``.
    """
    rng = np.random.default_rng([params.seed, index])
    q, qdot, kind = draw_state(params, robot, rng, unbounded=robot.unbounded)
    a = float(params.magnitudes[int(rng.integers(len(params.magnitudes)))])

    def desired(level, J):
        if level.kind == "posture":
            return posture_acceleration(robot, q, qdot, params.k_p, params.k_d)
        if level.hold:
            return -params.k_d * (J @ qdot)
        u = rng.standard_normal((len(J) // 3, 3))
        return (a * u / np.linalg.norm(u, axis=1, keepdims=True)).ravel()

    tasks = stack_tasks(robot, q, qdot, stack, desired)
    meta = {"set": set_name, "robot": robot.name, "stack": stack, "seed": params.seed, "index": index, "magnitude": a,
            **kind}
    return robot_problem(robot, q, qdot, tasks, params.box, params.T, name=f"{set_name}-{params.seed}-{index}",
                         meta=meta)


def robot_set(params: RobotSetParameters | None = None, set_name: str = "robot", **overrides) -> ProblemSet:
    """The seeded robot set; ``overrides`` replace fields of ``params``. ProblemError names an
    unknown robot, a stack that does not fit it or, for a torque box, a joint without a torque
    limit, before any problem is made."""
    params = with_overrides(RobotSetParameters, params, overrides, "robot")
    robot = load_robot(params.robot)
    if params.box != "kinematic":
        check_torque_limits(robot, params.box)
    stack = params.stack or DEFAULT_STACKS[robot.kind]
    stack_levels(stack, robot)
    problems = [robot_set_problem(params, i, robot, stack, set_name) for i in range(params.count)]
    generator = {"generator": "robot", **asdict(params), "stack": stack, "magnitudes": list(params.magnitudes)}
    return ProblemSet(name=set_name, problems=problems, generator=generator)
