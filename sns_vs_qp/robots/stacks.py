"""Task stacks from a robot state: named stacks of 1 to 6 levels, each a task of eq. (1).

A level controls one of (docs/robots.md, *Task stacks*):

- ``position``, ``orientation`` or ``pose`` of one or more frames of the robot, by their
  short names (``"ee"``, ``"elbow"``, ``"left_hand"``, ...): the rows of
  :func:`~sns_vs_qp.robots.state.frame_rows`, 3, 3 or 6 per frame, stacked in one task;
- ``com``: the centre of mass (3 rows), ``J_c qdd + Jdot_c qdot = xdd``;
- ``posture``: the configuration-space task ``qdd = xdd`` (``J = I``, eq. 11), whose desired
  acceleration :func:`posture_acceleration` pulls towards the middle of the joint ranges.

:data:`STACKS` holds the named stacks (``arm-*``, ``humanoid-*``); a stack fits a robot that
names all its frames. :func:`stack_tasks` builds the tasks at a state; the box is the
robot's, shaped from the state by :func:`~sns_vs_qp.robots.state.robot_problem`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import ProblemError
from ..problem import Task
from ..values import describe
from .state import ORIENTATION, POSE, POSITION, frame_rows

#: The rows of each frame level.
FRAME_ROWS = {"position": POSITION, "orientation": ORIENTATION, "pose": POSE}
#: The kinds of a level.
LEVEL_KINDS = (*FRAME_ROWS, "com", "posture")


@dataclass(frozen=True)
class Level:
    """One level of a stack: its name, what it controls (:data:`LEVEL_KINDS`) and the frames of a
    frame level; ``hold``: the level is brought to rest (a foot: the generator of docs/robots.md
    damps its velocity instead of moving it)."""

    name: str
    kind: str
    frames: tuple[str, ...] = ()
    hold: bool = False


_EE, _ELBOW = Level("ee", "position", ("ee",)), Level("elbow", "position", ("elbow",))
_POSTURE = Level("posture", "posture")
_FEET = Level("feet", "pose", ("left_foot", "right_foot"), hold=True)
_HANDS = Level("hands", "position", ("left_hand", "right_hand"))
_COM = Level("com", "com")

#: The named stacks, highest priority first.
STACKS: dict[str, tuple[Level, ...]] = {
    "arm-ee": (_EE,),
    "arm-ee-posture": (_EE, _POSTURE),
    "arm-ee-elbow-posture": (_EE, _ELBOW, _POSTURE),
    "arm-pose-elbow-posture": (Level("ee-pose", "pose", ("ee",)), _ELBOW, _POSTURE),
    "humanoid-hands": (_HANDS,),
    "humanoid-feet-hands": (_FEET, _HANDS),
    "humanoid-feet-com-hands-posture": (_FEET, _COM, _HANDS, _POSTURE),
    "humanoid-hands-feet-com-posture": (_HANDS, _FEET, _COM, _POSTURE),
    "humanoid-feet-com-lhand-rhand-torso-posture": (
        _FEET, _COM, Level("left-hand", "pose", ("left_hand",)), Level("right-hand", "pose", ("right_hand",)),
        Level("torso", "orientation", ("torso",)), _POSTURE,
    ),
}
#: The stack a robot gets when none is named, by its kind.
DEFAULT_STACKS = {"arm": "arm-ee-elbow-posture", "humanoid": "humanoid-hands-feet-com-posture"}


def stack_levels(stack: str, robot=None) -> tuple[Level, ...]:
    """The levels of ``stack`` (a name of :data:`STACKS`); with ``robot``, checked to fit it.

    ProblemError names an unknown stack, or the frames the robot does not name.
    """
    if not isinstance(stack, str) or stack not in STACKS:
        raise ProblemError(f"stack: unknown stack {describe(stack)}; one of {', '.join(STACKS)}")
    levels = STACKS[stack]
    if robot is not None:
        missing = [f for level in levels for f in level.frames if f not in robot.frames]
        if missing:
            fitting = [name for name in STACKS if name.startswith(f"{robot.kind}-")]
            raise ProblemError(f"stack {stack!r} needs the frames {', '.join(dict.fromkeys(missing))}, which the "
                               f"{robot.label} does not name; its stacks: {', '.join(fitting)}")
    return levels


def level_terms(robot, q, qdot, level: Level) -> tuple[np.ndarray, np.ndarray | None]:
    """``(J, Jdot qdot)`` of ``level`` at the state ``(q, qdot)`` (no drift, None, for the posture)."""
    if level.kind == "posture":
        return np.eye(robot.n), None
    if level.kind == "com":
        return robot.com_jacobian(q), robot.com_drift(q, qdot)
    rows = [frame_rows(robot, q, qdot, frame, FRAME_ROWS[level.kind]) for frame in level.frames]
    return np.vstack([J for J, _ in rows]), np.concatenate([drift for _, drift in rows])


def posture_acceleration(robot, q, qdot, k_p: float, k_d: float) -> np.ndarray:
    """The posture level's desired acceleration ``k_p (q_ref - q) - k_d qdot``, ``q_ref`` the
    middle of the joint ranges (``q_reference`` of :class:`~sns_vs_qp.robots.robot.Robot`)."""
    return k_p * (robot.q_reference - np.asarray(q, dtype=float)) - k_d * np.asarray(qdot, dtype=float)


def stack_tasks(robot, q, qdot, stack: str, desired: Callable[[Level, np.ndarray], np.ndarray]) -> tuple[Task, ...]:
    """The tasks of ``stack`` at the state ``(q, qdot)``, level k wanting ``desired(level_k, J_k)``.

    With :func:`~sns_vs_qp.robots.state.robot_problem` they make the problem at that state::

        tasks = stack_tasks(robot, q, qdot, "arm-ee-posture", desired)
        problem = robot_problem(robot, q, qdot, tasks, box="kinematic", T=1e-3)
    """
    tasks = []
    for level in stack_levels(stack, robot):
        J, drift = level_terms(robot, q, qdot, level)
        tasks.append(Task(J=J, xdd=desired(level, J), drift=drift, name=level.name))
    return tuple(tasks)
