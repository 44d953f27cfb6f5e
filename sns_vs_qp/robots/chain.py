"""Generated serial chains of n revolute joints, for robots of any size (docs/robots.md).

The chain ``chain-n`` (:func:`serial_chain`) stands straight up along the base's z axis at
``q = 0``, ``CHAIN_LENGTH`` long and ``CHAIN_MASS`` heavy whatever n, its joint axes cycling
through z (a twist), y and x (two bends); :func:`chain_model` gives its links and its limits,
which the rules of :mod:`sns_vs_qp.robots.models` read (the acceleration limit included).
Frames: ``"ee"`` (the tip) and ``"elbow"`` (the middle of the chain).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..errors import ProblemError
from ..values import describe
from .models import robot_from_model
from .robot import Robot

#: Length from the base to the tip [m] (about the LWR IV's 1.18 m), whatever n.
CHAIN_LENGTH = 1.2
#: Mass of the whole chain [kg] (the LWR IV's links weigh 12.4 kg).
CHAIN_MASS = 12.0
#: Radius of each link's cylinder [m].
CHAIN_RADIUS = 0.06
#: Joint range of a twist and of a bend [rad].
TWIST_RANGE, BEND_RANGE = math.radians(170.0), math.radians(120.0)
#: Velocity limit of every joint [rad/s].
CHAIN_VELOCITY = math.radians(100.0)
#: Gravity [m/s^2], as Pinocchio's model has it.
GRAVITY = 9.81
#: Joint axes in turn: z (twist), y, x (bends).
AXES = ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0))


def chain_model(n: int) -> pin.Model:
    """The ``pinocchio.Model`` of the n-joint chain.

    n links of length ``l = CHAIN_LENGTH / n``, joint ``i`` (1-based) at height ``(i - 1) l``,
    the tip at ``CHAIN_LENGTH``; the axes z, y, x in turn, starting with z. Each link is a
    solid cylinder of mass ``CHAIN_MASS / n`` and radius ``CHAIN_RADIUS`` along its length.
    Limits: range ``+-170 deg`` for a twist, ``+-120 deg`` for a bend (the LWR IV's, Sect. VII);
    velocity ``100 deg/s`` (the LWR IV's slowest joints); torque ``T_max,i = g CHAIN_MASS
    CHAIN_LENGTH ((n - i + 1) / n)^2``, twice the largest static gravity torque of joint i,
    that of the chain stretched horizontally (the ``n - i + 1`` links beyond it, their centre
    of mass ``(n - i + 1) l / 2`` away). The frame ``"elbow"`` is the end of link
    ``ceil(n / 2)``, ``"ee"`` the tip.

    Parameters
    ----------
    n : int
        The number of joints, at least 1.

    Returns
    -------
    pinocchio.Model
        The chain's model, named ``chain-n``.
    """
    model = pin.Model()
    model.name = f"chain-{n}"
    length, mass = CHAIN_LENGTH / n, CHAIN_MASS / n
    transverse = mass * (3.0 * CHAIN_RADIUS**2 + length**2) / 12.0
    inertia = pin.Inertia(mass, np.array([0.0, 0.0, length / 2.0]),
                          np.diag([transverse, transverse, mass * CHAIN_RADIUS**2 / 2.0]))
    parent = 0
    for i in range(n):
        axis = AXES[i % 3]
        span = TWIST_RANGE if i % 3 == 0 else BEND_RANGE
        torque = GRAVITY * CHAIN_MASS * CHAIN_LENGTH * ((n - i) / n) ** 2
        placement = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.0 if i == 0 else length]))
        parent = model.addJoint(parent, pin.JointModelRevoluteUnaligned(np.array(axis)), placement, f"joint{i + 1}",
                                np.array([torque]), np.array([CHAIN_VELOCITY]), np.array([-span]), np.array([span]))
        model.appendBodyToJoint(parent, inertia, pin.SE3.Identity())
    tip = pin.SE3(np.eye(3), np.array([0.0, 0.0, length]))
    model.addFrame(pin.Frame("elbow", math.ceil(n / 2), tip, pin.FrameType.OP_FRAME))
    model.addFrame(pin.Frame("ee", parent, tip, pin.FrameType.OP_FRAME))
    return model


def serial_chain(n: int) -> Robot:
    """The generated chain of ``n >= 1`` revolute joints (``load_robot("chain-n")``)."""
    if type(n) is not int or n < 1:
        raise ProblemError(f"n: a chain has an integer number of joints >= 1, got {describe(n)}")
    return robot_from_model(chain_model(n), {"ee": "ee", "elbow": "elbow"}, name=f"chain-{n}",
                            label=f"{n}-joint chain", kind="arm")
