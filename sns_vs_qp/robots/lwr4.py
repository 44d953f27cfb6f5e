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
from ..errors import ProblemError
from ..tolerances import JOINT_RANGE_ATOL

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


class LWR4:
    """Kinematics and dynamics of the 7-joint KUKA LWR IV (Pinocchio).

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
        self.n = 7
        self.limits = JointLimits(q_min=-Q_MAX, q_max=Q_MAX, v_max=V_MAX, a_min=-A_MAX, a_max=A_MAX)
        self.torque_limits = T_MAX.copy()
        self.torque_limits.setflags(write=False)
        self.model = self._build_model()
        self._data = self.model.createData()
        self._frame_ids = {name: self.model.getFrameId(name) for name in self.FRAMES}

    def _build_model(self) -> pin.Model:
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

    # ------------------------------------------------------------------ checks
    def _q(self, q) -> np.ndarray:
        q = self._vector(q, "q")
        lo, hi = self.limits.q_min - JOINT_RANGE_ATOL, self.limits.q_max + JOINT_RANGE_ATOL
        outside = np.flatnonzero((q < lo) | (q > hi))
        if outside.size:
            i = int(outside[0])
            raise ProblemError(
                f"q[{i}] = {q[i]} rad is outside the joint range "
                f"[{self.limits.q_min[i]}, {self.limits.q_max[i]}] of the LWR IV"
            )
        return q

    def _vector(self, value, name: str) -> np.ndarray:
        arr = np.asarray(value, dtype=float)
        if arr.shape != (self.n,):
            raise ProblemError(f"{name}: expected shape ({self.n},) for the LWR IV, got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            i = int(np.flatnonzero(~np.isfinite(arr))[0])
            raise ProblemError(f"{name}[{i}]: value {arr[i]} is not finite")
        return arr

    def _frame(self, frame: str) -> int:
        try:
            return self._frame_ids[frame]
        except (KeyError, TypeError):
            raise ProblemError(f"frame: unknown frame {frame!r}; the LWR IV has {', '.join(self.FRAMES)}") from None

    # ------------------------------------------------------------------ kinematics
    def position(self, q, frame: str = "ee") -> np.ndarray:
        """Position ``f(q)`` of ``frame``'s origin in the base frame, (3,) [m]."""
        fid = self._frame(frame)
        pin.forwardKinematics(self.model, self._data, self._q(q))
        return pin.updateFramePlacement(self.model, self._data, fid).translation.copy()

    def jacobian(self, q, frame: str = "ee") -> np.ndarray:
        """Jacobian ``J(q)`` of ``frame`` in eq. (1), (6, 7).

        Rows 0-2 map ``qdot`` to the linear velocity of the frame's origin, rows 3-5 to its
        angular velocity, both in base-frame axes (``LOCAL_WORLD_ALIGNED``).
        """
        fid = self._frame(frame)
        return pin.computeFrameJacobian(self.model, self._data, self._q(q), fid, pin.LOCAL_WORLD_ALIGNED)

    def drift(self, q, qdot, frame: str = "ee") -> np.ndarray:
        """The term ``Jdot(q, qdot) qdot`` of eq. (1) for ``frame``, (6,).

        It is the *classical* acceleration of the frame at ``qdd = 0`` (linear rows 0-2:
        the second time derivative of the origin's position; angular rows 3-5), in the
        same axes as :meth:`jacobian`. The spatial acceleration differs from it by
        ``omega x v`` in the linear part.
        """
        fid = self._frame(frame)
        q, qdot = self._q(q), self._vector(qdot, "qdot")
        pin.forwardKinematics(self.model, self._data, q, qdot, np.zeros(self.n))
        acc = pin.getFrameClassicalAcceleration(self.model, self._data, fid, pin.LOCAL_WORLD_ALIGNED)
        return acc.vector.copy()

    # ------------------------------------------------------------------ dynamics
    def mass_matrix(self, q) -> np.ndarray:
        """Inertia matrix ``M(q)`` of Sect. IV-A, (7, 7), symmetric positive definite."""
        return pin.crba(self.model, self._data, self._q(q)).copy()

    def nonlinear_effects(self, q, qdot) -> np.ndarray:
        """``n(q, qdot)`` of Sect. IV-A: centrifugal, Coriolis and gravity torques, (7,) [N m].

        The robot's torque is ``tau = M(q) qdd + n(q, qdot)``.
        """
        q, qdot = self._q(q), self._vector(qdot, "qdot")
        return pin.nonLinearEffects(self.model, self._data, q, qdot).copy()

    def gravity(self, q) -> np.ndarray:
        """Gravity torque ``g(q) = n(q, 0)``, (7,) [N m]."""
        return pin.computeGeneralizedGravity(self.model, self._data, self._q(q)).copy()

    def torque(self, q, qdot, qdd) -> np.ndarray:
        """Inverse dynamics ``tau = M(q) qdd + n(q, qdot)`` (recursive Newton-Euler), (7,) [N m]."""
        q, qdot, qdd = self._q(q), self._vector(qdot, "qdot"), self._vector(qdd, "qdd")
        return pin.rnea(self.model, self._data, q, qdot, qdd).copy()
