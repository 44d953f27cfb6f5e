"""Robot models (Pinocchio): the KUKA LWR IV, robots of example-robot-data, generated chains and
URDF files behind one interface; torque-shaped boxes; problems and task stacks from robot states."""

from .catalogue import ROBOTS, load_robot, robot_names
from .lwr4 import LWR4
from .robot import Robot
from .state import BOXES, ELBOW_Y, POSITION, damping_task, frame_task, robot_problem, state_box
from .torque_box import guaranteed_torque_box, paper_torque_box, worst_case_torque

__all__ = [
    "BOXES",
    "ELBOW_Y",
    "LWR4",
    "POSITION",
    "ROBOTS",
    "Robot",
    "damping_task",
    "frame_task",
    "guaranteed_torque_box",
    "load_robot",
    "paper_torque_box",
    "robot_names",
    "robot_problem",
    "serial_chain",
    "state_box",
    "worst_case_torque",
]

from .chain import serial_chain  # noqa: E402
