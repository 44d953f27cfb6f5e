"""A :class:`~sns_vs_qp.robots.robot.Robot` from a Pinocchio model: which joints move, and their limits.

The rules (docs/robots.md): grippers' joints and every joint of more than one velocity
coordinate are locked (:func:`locked_joints`: a floating base is fixed, so tasks on the feet
of a fixed-base humanoid are not balance); the limits are the model's where it has them,
and otherwise no range bound, :data:`DEFAULT_VELOCITY`, no torque limit; the acceleration
limit, which a URDF lacks, is ``v_max / ACCELERATION_TIME`` (:func:`model_limits`).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pinocchio as pin

from ..bounds import JointLimits
from ..errors import ProblemError
from ..tolerances import VALUE_LIMIT
from .robot import Robot

#: A joint whose name holds one of these words is a gripper's and is locked.
LOCKED_WORDS = ("finger", "gripper")
#: The velocity limit of a joint whose model has none [rad/s or m/s]: a slow joint (the
#: robots of docs/robots.md have 0.6 to 37 rad/s).
DEFAULT_VELOCITY = 1.0
#: The time a joint takes from rest to its velocity limit at its acceleration limit [s]:
#: ``A_max = v_max / ACCELERATION_TIME``. The LWR IV of Sect. VII takes 0.33 to 0.6 s
#: (100 to 180 deg/s at 300 deg/s^2); this setting is a brisker industrial arm's.
ACCELERATION_TIME = 0.25


def locked_joints(model: pin.Model) -> list[int]:
    """The ids of the joints that are locked: grippers' (:data:`LOCKED_WORDS`) and those of
    more than one velocity coordinate (a free-flyer, planar or spherical joint: a floating
    base is fixed). A URDF's root link is fixed to the world anyway: Pinocchio adds no
    free-flyer unless asked."""
    return [
        j for j in range(1, model.njoints)
        if model.joints[j].nv != 1 or any(word in model.names[j].lower() for word in LOCKED_WORDS)
    ]


def reduced_model(model: pin.Model) -> pin.Model:
    """``model`` with :func:`locked_joints` locked at the neutral configuration clipped into the range."""
    locked = locked_joints(model)
    if not locked:
        return model
    reference = np.clip(pin.neutral(model), model.lowerPositionLimit, model.upperPositionLimit)
    return pin.buildReducedModel(model, locked, reference)


def model_limits(model: pin.Model) -> tuple[JointLimits, np.ndarray, np.ndarray]:
    """The limits of a model whose every joint has one velocity coordinate.

    - Range: the model's ``lowerPositionLimit, upperPositionLimit``. A continuous joint
      (Pinocchio's ``(cos q, sin q)``) and a joint whose range is missing (``lower >= upper``,
      not finite, or beyond VALUE_LIMIT) have no range bound: ``q_min, q_max = -+VALUE_LIMIT``,
      which never binds.
    - Velocity: the model's ``velocityLimit``; where it is missing (0 or not finite),
      :data:`DEFAULT_VELOCITY`.
    - Acceleration (a URDF has none): ``A_max = -A_min = v_max / ACCELERATION_TIME``.
    - Torque: the model's ``effortLimit``; where it is missing (0 or not finite), ``inf``: the
      torque-shaped boxes (:func:`~sns_vs_qp.robots.state.state_box`) then refuse the robot.

    Parameters
    ----------
    model : pinocchio.Model
        The reduced model (:func:`reduced_model`).

    Returns
    -------
    limits : :class:`~sns_vs_qp.bounds.JointLimits`.
    torque_limits : (n,) [N m], ``inf`` where the model has none.
    unbounded : (n,) True for a joint without a range bound.
    """
    n = model.nv
    q_min, q_max = np.full(n, -VALUE_LIMIT), np.full(n, VALUE_LIMIT)
    unbounded = np.ones(n, dtype=bool)
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.nq != 1:  # continuous: (cos q, sin q)
            continue
        lo, hi = model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q]
        if -VALUE_LIMIT <= lo < hi <= VALUE_LIMIT:
            q_min[joint.idx_v], q_max[joint.idx_v], unbounded[joint.idx_v] = lo, hi, False
    v_max = np.array(model.velocityLimit, dtype=float)
    v_max[~(np.isfinite(v_max) & (v_max > 0))] = DEFAULT_VELOCITY
    torque = np.array(model.effortLimit, dtype=float)
    torque[~(np.isfinite(torque) & (torque > 0))] = np.inf
    a_max = v_max / ACCELERATION_TIME
    return JointLimits(q_min=q_min, q_max=q_max, v_max=v_max, a_min=-a_max, a_max=a_max), torque, unbounded


def default_frames(model: pin.Model) -> dict[str, str]:
    """The frames of a model that names none: ``"ee"`` its last frame, ``"elbow"`` the frame of its
    middle joint (joint ``ceil(n / 2)``)."""
    return {"ee": model.frames[len(model.frames) - 1].name, "elbow": model.names[(model.nv + 1) // 2]}


def robot_from_model(
    model: pin.Model, frames: Mapping[str, str] | None, name: str, label: str | None = None, kind: str = "arm"
) -> Robot:
    """The :class:`~sns_vs_qp.robots.robot.Robot` of ``model``: joints locked by :func:`reduced_model`,
    limits by :func:`model_limits`, ``frames`` by default :func:`default_frames` (of the reduced model).
    ProblemError when no joint moves."""
    model = reduced_model(model)
    if model.nv == 0:
        raise ProblemError(f"robot {name!r}: the model has no joint that moves (after locking "
                           f"{', '.join(LOCKED_WORDS)} and multi-dof joints)")
    frames = default_frames(model) if frames is None else frames
    limits, torque_limits, unbounded = model_limits(model)
    return Robot(model, limits, torque_limits, frames, name=name, label=label, kind=kind, unbounded=unbounded)
