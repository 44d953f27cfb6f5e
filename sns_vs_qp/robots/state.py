"""Problems from a robot state ``(q, qdot)``: tasks of eq. (1) and the box of eq. (7).

The robot is any object with the interface of :class:`~sns_vs_qp.robots.robot.Robot`
(``jacobian``, ``drift``, ``mass_matrix``, ``nonlinear_effects``, ``limits``,
``torque_limits``). Whole stacks of tasks for any robot are :mod:`sns_vs_qp.robots.stacks`. A
closed-loop simulation builds its problem at each sampling instant with these three functions::

    tasks = (frame_task(robot, q, qdot, "ee", POSITION, xdd_1, "ee"),      # eq. (16)
             frame_task(robot, q, qdot, "elbow", ELBOW_Y, xdd_2, "elbow-y"),  # eq. (19)
             damping_task(qdot, k_d=1000.0))                               # eq. (14)
    problem = robot_problem(robot, q, qdot, tasks, box="kinematic", T=1e-3)
"""

from __future__ import annotations

import numpy as np

from ..bounds import shape_bounds
from ..errors import ProblemError
from ..problem import Problem, Task
from ..tolerances import INNER_BOX_SHRINK
from .torque_box import guaranteed_torque_box, paper_torque_box

#: Rows of a 6-row frame Jacobian: the position (linear part, 3 rows).
POSITION = (0, 1, 2)
#: Rows of a 6-row frame Jacobian: the orientation (angular part, 3 rows).
ORIENTATION = (3, 4, 5)
#: Rows of a 6-row frame Jacobian: position and orientation.
POSE = (0, 1, 2, 3, 4, 5)
#: The y coordinate of the position (1 row): the elbow task of Sect. VII, eq. (18).
ELBOW_Y = (1,)

#: The row sets above as slices: views, the same numbers as indexing with the rows.
_ROW_SLICES = {POSITION: slice(0, 3), ORIENTATION: slice(3, 6), POSE: slice(0, 6), ELBOW_Y: slice(1, 2)}

#: Box kinds of :func:`state_box`; ``"torque-exact"`` is the kinematic box with the torque rows
#: of :func:`~sns_vs_qp.robots.state.torque_rows` (:func:`robot_problem`).
BOXES = ("kinematic", "torque-paper", "torque-guaranteed", "torque-exact")


def row_index(rows) -> slice | list[int]:
    """``rows`` (indices into a frame's 6 rows, linear 0-2, angular 3-5) as an index of a
    frame's Jacobian or drift: a slice for the row sets above, a list otherwise."""
    index: slice | list[int] | None = _ROW_SLICES.get(rows) if type(rows) is tuple else None
    return list(rows) if index is None else index


def frame_rows(robot, q, qdot, frame: str, rows) -> tuple[np.ndarray, np.ndarray]:
    """``(J, Jdot qdot)`` of eq. (1) on the given ``rows`` (linear 0-2, angular 3-5) of ``frame``'s motion."""
    index = row_index(rows)
    return robot.jacobian(q, frame)[index], robot.drift(q, qdot, frame)[index]


def frame_task(robot, q, qdot, frame: str, rows, xdd, name: str = "") -> Task:
    """The task ``J qdd + Jdot qdot = xdd`` (eq. 1) on the given ``rows`` of ``frame``'s motion.

    Parameters
    ----------
    robot : the robot model.
    q, qdot : (n,) state.
    frame : a frame of the robot (``"ee"``, ``"elbow"`` for the LWR IV).
    rows : indices into the 6 rows (linear 0-2, angular 3-5), e.g. :data:`~sns_vs_qp.robots.state.POSITION`.
    xdd : (len(rows),) desired task acceleration.
    name : label of the level.
    """
    J, drift = frame_rows(robot, q, qdot, frame, rows)
    return Task(J=J, xdd=xdd, drift=drift, name=name or frame)


def damping_task(qdot, k_d: float, name: str = "damping") -> Task:
    """The configuration-space task of self-motion damping, ``qdd_CS = -k_d qdot`` (eqs. 11, 14).

    ``J = I`` and no drift; ``k_d > 0`` may be large: the scaling takes care of it (Sect. VI).
    """
    xdd = damping_acceleration(qdot, k_d)
    return Task(J=np.eye(len(xdd)), xdd=xdd, name=name)


def damping_acceleration(qdot, k_d: float) -> np.ndarray:
    """``qdd_CS = -k_d qdot`` of eq. (14), (n,) (:func:`damping_task`'s ``xdd``)."""
    if not (np.isfinite(k_d) and k_d > 0):
        raise ProblemError(f"k_d: the damping gain of eq. (14) must be positive, got {k_d}")
    return -k_d * np.asarray(qdot, dtype=float)


def state_box(robot, q, qdot, box: str = "kinematic", T: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """The box of eq. (7) at the state ``(q, qdot)``.

    Parameters
    ----------
    box : ``"kinematic"``: the acceleration limits ``A_min, A_max`` of ``robot.limits`` (eq. 4,
        the paper's Sect. VII setting); ``"torque-paper"``: the paper's torque-shaped box
        (:func:`~sns_vs_qp.robots.torque_box.paper_torque_box`, an approximation);
        ``"torque-guaranteed"``: :func:`~sns_vs_qp.robots.torque_box.guaranteed_torque_box`;
        ``"torque-exact"``: the kinematic box (its torque limits are rows, :func:`~sns_vs_qp.robots.state.torque_rows`).
        Each is intersected with the velocity and range bounds (5)-(6) by
        :func:`~sns_vs_qp.bounds.shape_bounds`. A torque box needs a torque limit at every
        joint (ProblemError otherwise).
    T : sampling time [s].

    Returns
    -------
    lower, upper : (n,) arrays.
    """
    if box not in BOXES:
        raise ProblemError(f"box: unknown box {box!r}; one of {', '.join(BOXES)}")
    if box != "kinematic":
        check_torque_limits(robot, box)
    if box in ("kinematic", "torque-exact"):
        return shape_bounds(q, qdot, robot.limits, T)
    torque_box = paper_torque_box if box == "torque-paper" else guaranteed_torque_box
    a_min, a_max = torque_box(robot.mass_matrix(q), robot.nonlinear_effects(q, qdot), robot.torque_limits)
    return shape_bounds(q, qdot, robot.limits, T, a_min=a_min, a_max=a_max)


def check_torque_limits(robot, box: str) -> None:
    """ProblemError naming the robot and a joint without a torque limit (``inf``), for the box ``box``."""
    missing = np.flatnonzero(~np.isfinite(robot.torque_limits))
    if missing.size:
        label = getattr(robot, "label", "robot")
        raise ProblemError(f"box: {box!r} needs a torque limit at every joint; joint {int(missing[0])} of the "
                           f"{label} has none (its model has no effortLimit there)")


def torque_rows(robot, q, qdot, lower, upper) -> dict[str, np.ndarray]:
    """The torque limits ``|M(q) qdd + n(q, qdot)| <= T_max`` (Sect. IV-A) as rows, and an inner box.

    .. math:: G = \\begin{bmatrix} M \\\\ -M \\end{bmatrix}, \\quad
              h = \\begin{bmatrix} T_{max} - n \\\\ T_{max} + n \\end{bmatrix}

    (``G qdd <= h``, the exact torque polytope), and as the inner box the guaranteed torque box
    (:func:`~sns_vs_qp.robots.torque_box.guaranteed_torque_box`) shrunk about its centre by
    INNER_BOX_SHRINK, so that in floats it stays inside the rows, intersected with the box
    ``[lower, upper]``. The inner box is empty (``inner_lower > inner_upper`` at a joint) when
    the two do not meet; :class:`~sns_vs_qp.problem.Problem` rejects it then.

    Parameters
    ----------
    robot : the robot model, with a torque limit at every joint.
    q, qdot : (n,) state.
    lower, upper : (n,) the box of eq. (7) (:func:`state_box`).

    Returns
    -------
    dict
        ``G`` (2n, n), ``h`` (2n,), ``inner_lower``, ``inner_upper`` (n,): the keywords of
        :class:`~sns_vs_qp.problem.Problem`.
    """
    check_torque_limits(robot, "torque-exact")
    M, n, T_max = robot.mass_matrix(q), robot.nonlinear_effects(q, qdot), robot.torque_limits
    a_min, a_max = guaranteed_torque_box(M, n, T_max)
    centre, half = 0.5 * (a_min + a_max), (0.5 - 0.5 * INNER_BOX_SHRINK) * (a_max - a_min)
    return {"G": np.vstack([M, -M]), "h": np.concatenate([T_max - n, T_max + n]),
            "inner_lower": np.maximum(lower, centre - half), "inner_upper": np.minimum(upper, centre + half)}


def robot_problem(
    robot, q, qdot, tasks, box: str = "kinematic", T: float = 1e-3, name: str = "", meta: dict | None = None
) -> Problem:
    """The :class:`~sns_vs_qp.problem.Problem` of ``tasks`` under :func:`state_box` at ``(q, qdot)``.

    ``meta`` gets ``q``, ``qdot``, ``box`` and ``T`` added, so that the problem says where it
    came from. With ``box="torque-exact"`` the problem has the rows and the inner box of
    :func:`~sns_vs_qp.robots.state.torque_rows`.
    """
    lower, upper = state_box(robot, q, qdot, box, T)
    rows = torque_rows(robot, q, qdot, lower, upper) if box == "torque-exact" else {}
    state = {"q": np.asarray(q, dtype=float).tolist(), "qdot": np.asarray(qdot, dtype=float).tolist()}
    info = {**state, "box": box, "T": T}
    return Problem(tasks=tuple(tasks), lower=lower, upper=upper, name=name, meta={**(meta or {}), **info}, **rows)
