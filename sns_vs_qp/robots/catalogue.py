"""Robots by name: the LWR IV, robots of example-robot-data, generated chains, a URDF file.

:func:`load_robot` takes

- ``"lwr4"``: the KUKA LWR IV of Sect. VII (:class:`~sns_vs_qp.robots.lwr4.LWR4`);
- a name of :data:`ROBOTS`: a URDF of the ``example-robot-data`` package (its models folder,
  :func:`example_robot_data_dir`), loaded by Pinocchio without a free-flyer;
- ``"chain-N"``: the generated chain of N joints (:func:`~sns_vs_qp.robots.chain.serial_chain`);
- a path to a URDF file: an arm whose ``"ee"`` is the model's last frame and ``"elbow"`` the
  frame of its middle joint.

Limits and locked joints follow :mod:`sns_vs_qp.robots.models`; docs/robots.md lists them.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

from ..errors import ProblemError
from ..values import describe


@dataclass(frozen=True)
class CatalogueEntry:
    """A robot of example-robot-data: its URDF under the models folder, kind, frames, and label."""

    urdf: str
    kind: str
    frames: dict
    label: str


_HUMANOID_FRAMES = ("left_hand", "right_hand", "left_foot", "right_foot", "torso")

#: The robots of example-robot-data by name.
ROBOTS = {
    "panda": CatalogueEntry("panda_description/urdf/panda.urdf", "arm",
                            {"ee": "panda_hand_tcp", "elbow": "panda_link4"}, "Franka Emika Panda"),
    "ur5": CatalogueEntry("ur_description/urdf/ur5_robot.urdf", "arm",
                          {"ee": "tool0", "elbow": "forearm_link"}, "UR5"),
    "kinova": CatalogueEntry("kinova_description/robots/kinova.urdf", "arm",
                             {"ee": "j2s6s200_end_effector", "elbow": "j2s6s200_link_3"}, "Kinova Jaco 2 (6 joints)"),
    "talos": CatalogueEntry("talos_data/robots/talos_reduced.urdf", "humanoid", dict(zip(_HUMANOID_FRAMES, (
        "gripper_left_base_link", "gripper_right_base_link", "left_sole_link", "right_sole_link", "torso_2_link"))),
        "PAL Talos"),
    "g1": CatalogueEntry("g1_description/urdf/g1_29dof_rev_1_0.urdf", "humanoid", dict(zip(_HUMANOID_FRAMES, (
        "left_rubber_hand", "right_rubber_hand", "left_ankle_roll_link", "right_ankle_roll_link", "torso_link"))),
        "Unitree G1 (29 joints)"),
}
#: The humanoid of the ``humanoid`` set.
HUMANOID = "talos"
#: Where example-robot-data keeps its models, below the installed package's root (the
#: pip wheel's cmeel prefix) or below the Python prefix (conda, robotpkg).
MODEL_DIRS = ("cmeel.prefix/share/example-robot-data/robots", "share/example-robot-data/robots")


def robot_names() -> tuple[str, ...]:
    """The names :func:`load_robot` knows, besides ``chain-N`` and URDF paths."""
    return ("lwr4", *ROBOTS)


def example_robot_data_dir() -> Path:
    """The models folder of the installed ``example-robot-data`` package; ProblemError if there is none."""
    roots = [Path(sys.prefix)]
    try:
        roots.insert(0, Path(str(metadata.distribution("example-robot-data").locate_file(""))))
    except metadata.PackageNotFoundError:
        pass
    for root in roots:
        for sub in MODEL_DIRS:
            if (root / sub).is_dir():
                return root / sub
    raise ProblemError("robot: the models of example-robot-data are not installed (pip install example-robot-data)")


def load_robot(name_or_path: str):
    """The :class:`~sns_vs_qp.robots.robot.Robot` named ``name_or_path`` (see the module's list).

    ProblemError names an unknown robot, a bad chain size, or a URDF file that is missing or
    that Pinocchio cannot read.
    """
    if not isinstance(name_or_path, str | Path):
        raise ProblemError(f"robot: expected a robot name or a URDF path, got {describe(name_or_path)}")
    name = str(name_or_path)
    if name == "lwr4":
        from .lwr4 import LWR4

        return LWR4()
    if name in ROBOTS:
        entry = ROBOTS[name]
        return _from_urdf(example_robot_data_dir() / entry.urdf, entry.frames, name, entry.label, entry.kind)
    if name.startswith("chain-"):
        from .chain import serial_chain

        size = name.removeprefix("chain-")
        if not (size.isdigit() and int(size) >= 1):
            raise ProblemError(f"robot: {name!r}: a chain is chain-N with N an integer >= 1")
        return serial_chain(int(size))
    if name.lower().endswith(".urdf"):
        return _from_urdf(Path(name), None, Path(name).stem, None, "arm")
    raise ProblemError(f"robot: unknown robot {name!r}; one of {', '.join(robot_names())}, chain-N (N joints) "
                       "or the path of a .urdf file")


def _from_urdf(path: Path, frames: dict | None, name: str, label: str | None, kind: str):
    """The robot of the URDF at ``path``; for ``frames=None`` the rule of a URDF path (module docstring)."""
    import pinocchio as pin

    from .models import robot_from_model

    try:
        found = path.is_file()
    except (OSError, ValueError):  # a name the system cannot take (too long, a NUL)
        found = False
    if not found:
        raise ProblemError(f"robot: {path}: no such URDF file")
    try:
        model = pin.buildModelFromUrdf(str(path))
    except (ValueError, RuntimeError) as exc:
        raise ProblemError(f"robot: {path}: Pinocchio cannot read it as URDF ({exc})") from None
    return robot_from_model(model, frames, name=name, label=label, kind=kind)
