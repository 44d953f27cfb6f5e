"""One robot interface for every Pinocchio model: kinematics, dynamics and limits.

A :class:`Robot` is a fixed-base model of ``n`` one-degree-of-freedom joints (revolute,
prismatic or continuous), ``q`` holding one coordinate per joint: the angle or the
displacement. A continuous joint, which Pinocchio writes as ``(cos q, sin q)``, is given
by its angle too; the model's configuration is ``pin.integrate(model, neutral, q)``, the
same numbers as ``q`` for a model without continuous joints. How a model's limits are read
and completed is :mod:`sns_vs_qp.robots.models` (docs/robots.md).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import replace

import numpy as np
import pinocchio as pin

from ..bounds import JointLimits
from ..errors import ProblemError
from ..tolerances import JOINT_RANGE_ATOL


class Robot:
    """Kinematics and dynamics of a fixed-base robot (Pinocchio), and its joint limits.

    Frames are named by the robot's own short names (``frames``, e.g. ``"ee"``,
    ``"left_foot"``) or by any frame name of its Pinocchio model. Every method checks its
    arguments and raises :class:`~sns_vs_qp.errors.ProblemError` naming the bad one.

    Parameters
    ----------
    model : a ``pinocchio.Model`` whose every joint has one velocity coordinate (``nv`` joints).
    limits : :class:`~sns_vs_qp.bounds.JointLimits` of eq. (4), one entry per joint.
    torque_limits : (n,) ``T_max`` of Sect. IV-A [N m]; ``inf`` for a joint without one.
    frames : short name -> frame name of the model.
    name : the robot's name (``load_robot``'s); label : how messages name it.
    kind : ``"arm"`` or ``"humanoid"``: which task stacks are its own (docs/robots.md).
    unbounded : (n,) True for a joint without a range bound (its ``q_min, q_max`` are
        ``-+VALUE_LIMIT``); by default none.

    Attributes
    ----------
    n : the number of joints, ``model.nv``.
    limits, torque_limits, model, frames, name, label, kind, unbounded : as given (``label``
        by default ``name``; ``torque_limits`` and ``unbounded`` read-only).
    q_reference : (n,) the middle of each joint's range, 0 for a joint without one (the
        posture task's reference, :mod:`sns_vs_qp.robots.stacks`).
    """

    def __init__(
        self,
        model: pin.Model,
        limits: JointLimits,
        torque_limits,
        frames: Mapping[str, str],
        name: str,
        label: str | None = None,
        kind: str = "arm",
        unbounded=None,
    ) -> None:
        self.model = model
        self.n = model.nv
        self.name = name
        self.label = label or name
        self.kind = kind
        if limits.n != self.n:
            raise ProblemError(f"limits: {limits.n} joints for the {self.n} of the {self.label}")
        self.limits = limits
        self.torque_limits = np.array(torque_limits, dtype=float)
        self.torque_limits.setflags(write=False)
        self.unbounded = np.zeros(self.n, bool) if unbounded is None else np.array(unbounded, dtype=bool)
        self.unbounded.setflags(write=False)
        self.q_reference = np.where(self.unbounded, 0.0, 0.5 * (limits.q_min + limits.q_max))
        self.q_reference.setflags(write=False)
        self.frames = dict(frames)
        for short, frame in self.frames.items():
            if not model.existFrame(frame):
                raise ProblemError(f"frames: {short!r} -> {frame!r} is not a frame of the {self.label}'s model")
        self._frame_ids = {short: model.getFrameId(frame) for short, frame in self.frames.items()}
        self._data = model.createData()
        self._neutral = pin.neutral(model) if model.nq != model.nv else None
        self._zero = np.zeros(self.n)

    # ------------------------------------------------------------------ checks
    def _q(self, q) -> np.ndarray:
        """``q`` checked (shape, finite, inside the range), as the model's configuration."""
        q = self._vector(q, "q")
        lo, hi = self.limits.q_min - JOINT_RANGE_ATOL, self.limits.q_max + JOINT_RANGE_ATOL
        outside = np.flatnonzero((q < lo) | (q > hi))
        if outside.size:
            i = int(outside[0])
            raise ProblemError(
                f"q[{i}] = {q[i]} rad is outside the joint range "
                f"[{self.limits.q_min[i]}, {self.limits.q_max[i]}] of the {self.label}"
            )
        return q if self._neutral is None else pin.integrate(self.model, self._neutral, q)

    def _vector(self, value, name: str) -> np.ndarray:
        arr = np.asarray(value, dtype=float)
        if arr.shape != (self.n,):
            raise ProblemError(f"{name}: expected shape ({self.n},) for the {self.label}, got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            i = int(np.flatnonzero(~np.isfinite(arr))[0])
            raise ProblemError(f"{name}[{i}]: value {arr[i]} is not finite")
        return arr

    def _frame(self, frame: str) -> int:
        fid = self._frame_ids.get(frame) if isinstance(frame, str) else None
        if fid is not None:
            return fid
        if isinstance(frame, str) and self.model.existFrame(frame):
            return self.model.getFrameId(frame)
        raise ProblemError(f"frame: unknown frame {frame!r}; the {self.label} has {', '.join(self.frames)} "
                           "(or a frame name of its Pinocchio model)")

    # ------------------------------------------------------------------ kinematics
    def position(self, q, frame: str = "ee") -> np.ndarray:
        """Position ``f(q)`` of ``frame``'s origin in the base frame, (3,) [m]."""
        fid = self._frame(frame)
        pin.forwardKinematics(self.model, self._data, self._q(q))
        return pin.updateFramePlacement(self.model, self._data, fid).translation.copy()

    def rotation(self, q, frame: str = "ee") -> np.ndarray:
        """Orientation of ``frame`` in the base frame, (3, 3) (its axes as columns)."""
        fid = self._frame(frame)
        pin.forwardKinematics(self.model, self._data, self._q(q))
        return pin.updateFramePlacement(self.model, self._data, fid).rotation.copy()

    def jacobian(self, q, frame: str = "ee") -> np.ndarray:
        """Jacobian ``J(q)`` of ``frame`` in eq. (1), (6, n).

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
        pin.forwardKinematics(self.model, self._data, q, qdot, self._zero)
        acc = pin.getFrameClassicalAcceleration(self.model, self._data, fid, pin.LOCAL_WORLD_ALIGNED)
        return acc.vector.copy()

    def com(self, q) -> np.ndarray:
        """Position of the centre of mass in the base frame, (3,) [m]."""
        return pin.centerOfMass(self.model, self._data, self._q(q)).copy()

    def com_jacobian(self, q) -> np.ndarray:
        """Jacobian of the centre of mass, (3, n): ``dc/dt = J_c qdot``."""
        return pin.jacobianCenterOfMass(self.model, self._data, self._q(q)).copy()

    def com_drift(self, q, qdot) -> np.ndarray:
        """``Jdot_c qdot``, the acceleration of the centre of mass at ``qdd = 0``, (3,)."""
        q, qdot = self._q(q), self._vector(qdot, "qdot")
        pin.centerOfMass(self.model, self._data, q, qdot, self._zero)
        return self._data.acom[0].copy()

    # ------------------------------------------------------------------ dynamics
    def mass_matrix(self, q) -> np.ndarray:
        """Inertia matrix ``M(q)`` of Sect. IV-A, (n, n), symmetric positive definite."""
        return pin.crba(self.model, self._data, self._q(q)).copy()

    def nonlinear_effects(self, q, qdot) -> np.ndarray:
        """``n(q, qdot)`` of Sect. IV-A: centrifugal, Coriolis and gravity torques, (n,) [N m].

        The robot's torque is ``tau = M(q) qdd + n(q, qdot)``.
        """
        q, qdot = self._q(q), self._vector(qdot, "qdot")
        return pin.nonLinearEffects(self.model, self._data, q, qdot).copy()

    def gravity(self, q) -> np.ndarray:
        """Gravity torque ``g(q) = n(q, 0)``, (n,) [N m]."""
        return pin.computeGeneralizedGravity(self.model, self._data, self._q(q)).copy()

    def torque(self, q, qdot, qdd) -> np.ndarray:
        """Inverse dynamics ``tau = M(q) qdd + n(q, qdot)`` (recursive Newton-Euler), (n,) [N m]."""
        q, qdot, qdd = self._q(q), self._vector(qdot, "qdot"), self._vector(qdd, "qdd")
        return pin.rnea(self.model, self._data, q, qdot, qdd).copy()

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, n={self.n}, kind={self.kind!r})"


def stronger_robot(robot: Robot, factor: float) -> Robot:
    """``robot`` with its acceleration limits ``A_min, A_max`` multiplied by ``factor`` (the
    closed loop's ``a_max_factor``, :class:`~sns_vs_qp.closed_loop.scenarios.Settings`; the
    lwr-torque set's); ``robot`` itself when 1."""
    if factor == 1.0:
        return robot
    stronger = copy.copy(robot)
    limits = robot.limits
    stronger.limits = replace(limits, a_min=factor * limits.a_min, a_max=factor * limits.a_max)
    return stronger
