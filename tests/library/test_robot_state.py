"""Problems from robot states: the tasks of eq. (1), eq. (14), and the box of eq. (7)."""

import numpy as np
import pytest

from sns_vs_qp import ProblemError, shape_bounds
from sns_vs_qp.robots import LWR4
from sns_vs_qp.robots.lwr4 import Q0
from sns_vs_qp.robots.state import ELBOW_Y, POSITION, damping_task, frame_task, robot_problem, state_box

ROBOT = LWR4()
QDOT = np.linspace(-0.5, 0.5, 7)


def test_frame_task_takes_the_rows_of_the_jacobian_and_the_drift():
    task = frame_task(ROBOT, Q0, QDOT, "elbow", ELBOW_Y, [0.3], "elbow-y")
    assert np.array_equal(task.J, ROBOT.jacobian(Q0, "elbow")[1:2])
    assert np.array_equal(task.drift, ROBOT.drift(Q0, QDOT, "elbow")[1:2])
    assert task.name == "elbow-y" and np.array_equal(task.xdd, [0.3])
    assert frame_task(ROBOT, Q0, QDOT, "ee", POSITION, np.zeros(3)).J.shape == (3, 7)


def test_damping_task_is_eq14():
    task = damping_task(QDOT, k_d=1000.0)
    assert task.is_configuration_space and np.array_equal(task.xdd, -1000.0 * QDOT)
    with pytest.raises(ProblemError, match="k_d.*positive, got -1"):
        damping_task(QDOT, k_d=-1.0)


def test_robot_problem_carries_its_state_and_the_kinematic_box():
    tasks = [frame_task(ROBOT, Q0, QDOT, "ee", POSITION, np.ones(3)), damping_task(QDOT, 10.0)]
    problem = robot_problem(ROBOT, Q0, QDOT, tasks, name="p", meta={"index": 3})
    lower, upper = shape_bounds(Q0, QDOT, ROBOT.limits, 1e-3)
    assert np.array_equal(problem.lower, lower) and np.array_equal(problem.upper, upper)
    assert problem.meta == {"index": 3, "q": Q0.tolist(), "qdot": QDOT.tolist(), "box": "kinematic", "T": 1e-3}
    assert problem.sizes == (3, 7)


def test_unknown_box_is_a_clear_error():
    with pytest.raises(ProblemError, match="unknown box 'torque'"):
        state_box(ROBOT, Q0, QDOT, "torque")
