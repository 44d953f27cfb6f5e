"""The KUKA LWR IV of Sect. VII as a Pinocchio model, built in code from its numbers.

Kinematics (standard Denavit-Hartenberg, ``a_i = 0``, ``theta_i = q_i``)::

    alpha = (+pi/2, -pi/2, -pi/2, +pi/2, +pi/2, -pi/2, 0)
    d     = (0.3105, 0, 0.4, 0, 0.39, 0, 0.078) m

written here as the equivalent URDF-style chain: every joint frame parallel to the base at
``q = 0``, joint axes ``z, -y, z, +y, z, -y, z``, joint origins at 0.102, 0.3105, 0.502,
0.7105, 0.902, 1.1005, 1.1785 m above the base, the flange at the origin of joint 7 (the
split of the DH lengths between joints on one axis does not change the kinematics; this one
is the split of the CAD model the inertias come from). Inertias are CAD-derived values,
each in the frame of the joint that moves the link. The limits are the paper's (Sect. VII)
and the LWR 4+ data sheet's torques.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..bounds import JointLimits
from .robot import Robot

DEG = np.pi / 180.0

#: Joint ``i`` sits this far along z above joint ``i - 1`` (joint 1: above the base) [m].
JOINT_OFFSETS = (0.102, 0.2085, 0.1915, 0.2085, 0.1915, 0.1985, 0.078)
#: Joint axes in the joint frames (all parallel to the base at q = 0).
JOINT_AXES = ((0, 0, 1), (0, -1, 0), (0, 0, 1), (0, 1, 0), (0, 0, 1), (0, -1, 0), (0, 0, 1))

#: Per link: mass [kg], centre of mass [m] and (ixx, iyy, izz, iyz) about it [kg m^2],
#: in the frame of the joint that moves the link.
LINK_INERTIAS = (
    (2.3034, (0.0, 0.02333, 0.11815), (0.015608, 0.015347, 0.004407, 0.003192)),
    (2.3034, (0.0, -0.03275, 0.07366), (0.014235, 0.014132, 0.004248, 0.002281)),
    (2.3034, (0.0, -0.02333, 0.11815), (0.015610, 0.015348, 0.004407, -0.003192)),
    (2.3034, (0.0, 0.03274, 0.07366), (0.014234, 0.014132, 0.004248, -0.002281)),
    (1.6006, (0.0, 0.02078, 0.08621), (0.008808, 0.008135, 0.003597, 0.002614)),
    (1.4930, (0.0, -0.00452, -0.00295), (0.002985, 0.002998, 0.003236, -2.5e-5)),
    (0.1087, (0.0, 0.0, -0.01581), (4.18e-5, 4.18e-5, 7.01e-5, 0.0)),
)

#: Joint range Q_max = -Q_min (Sect. VII) [rad].
Q_MAX = np.array([170, 120, 170, 120, 170, 120, 170]) * DEG
#: Joint velocity limit V_max (Sect. VII) [rad/s].
V_MAX = np.array([100, 110, 100, 130, 130, 180, 180]) * DEG
#: Joint acceleration limit A_max = -A_min, 300 deg/s^2 for every joint (Sect. VII) [rad/s^2].
A_MAX = np.full(7, 300.0) * DEG
#: Joint torque limit T_max (LWR 4+ data sheet) [N m].
T_MAX = np.array([176.0, 176.0, 100.0, 100.0, 100.0, 38.0, 38.0])
#: The start configuration of the paper's simulations, q(0) = (0, 45, 45, 45, 0, 0, 0) deg.
Q0 = np.array([0, 45, 45, 45, 0, 0, 0]) * DEG


class LWR4(Robot):
    """Kinematics and dynamics of the 7-joint KUKA LWR IV (Pinocchio): a :class:`~sns_vs_qp.robots.robot.Robot`
    built from the numbers above, with the paper's limits (Sect. VII).

    Frames: ``"ee"`` (the flange), ``"elbow"`` (origin of joint 4, fixed on the upper arm)
    and ``"wrist"`` (origin of joint 6, fixed on the forearm). Every method checks its
    arguments and raises :class:`~sns_vs_qp.errors.ProblemError` naming the bad one.

    Attributes
    ----------
    n : number of joints, 7.
    limits : :class:`~sns_vs_qp.bounds.JointLimits`, the bounds of eq. (4) of Sect. VII.
    torque_limits : (7,) T_max of Sect. IV-A, ``|tau_i| <= T_max,i`` [N m].
    model : the ``pinocchio.Model``.
    """

    FRAMES = ("ee", "elbow", "wrist")

    def __init__(self) -> None:
        limits = JointLimits(q_min=-Q_MAX, q_max=Q_MAX, v_max=V_MAX, a_min=-A_MAX, a_max=A_MAX)
        super().__init__(lwr4_model(), limits, T_MAX, {frame: frame for frame in self.FRAMES}, name="lwr4",
                         label="LWR IV", kind="arm")


def lwr4_model() -> pin.Model:
    """The LWR IV's ``pinocchio.Model``: the chain, inertias and limits above, and its frames."""
    model = pin.Model()
    model.name = "kuka_lwr4"
    parent = 0
    for i, (offset, axis, (mass, com, (ixx, iyy, izz, iyz))) in enumerate(
        zip(JOINT_OFFSETS, JOINT_AXES, LINK_INERTIAS)
    ):
        placement = pin.SE3(np.eye(3), np.array([0.0, 0.0, offset]))
        joint = pin.JointModelRevoluteUnaligned(np.array(axis, dtype=float))
        parent = model.addJoint(
            parent, joint, placement, f"joint{i + 1}",
            T_MAX[i:i + 1], V_MAX[i:i + 1], -Q_MAX[i:i + 1], Q_MAX[i:i + 1],
        )
        inertia = np.array([[ixx, 0.0, 0.0], [0.0, iyy, iyz], [0.0, iyz, izz]])
        model.appendBodyToJoint(parent, pin.Inertia(mass, np.array(com), inertia), pin.SE3.Identity())
    # Elbow = origin of joint 4 on link 3; wrist = origin of joint 6 on link 5.
    for name, joint_id in (("elbow", 4), ("wrist", 6)):
        model.addFrame(pin.Frame(name, joint_id - 1, model.jointPlacements[joint_id], pin.FrameType.OP_FRAME))
    model.addFrame(pin.Frame("ee", parent, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    return model
