"""The robots guidewalk knows, by name, with what their walking environments need to know."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from robots.compass import compass_description
from robots.description import RobotDescription
from robots.erd_robots import bolt_description, talos_legs_description
from robots.infant import infant_description
from robots.mimo import mimo_description

__all__ = ["ROBOTS", "Robot", "get_robot"]


@dataclass(frozen=True)
class Robot:
    """A robot's entry: how to build its description and what a walker needs to know of it (its
    learning settings and environment are in `rl.profiles`)."""

    name: str
    description: Callable[[], RobotDescription]
    """Builds the description (MIMo's reads the folder named by $MIMO_ASSETS)."""
    dof: int
    """Degrees of freedom, the length of v (6 of them for a free-floating base)."""
    foot_sites: tuple[str, ...]
    """Sites at the points or soles the feet stand on, left (or stance-capable leg a) first."""
    pelvis: str
    """The body the legs hang from, whose height and attitude say whether the robot stands."""
    summary: str

    def standing_configuration(self, description: RobotDescription | None = None) -> np.ndarray:
        """Pinocchio q of the robot standing on a level floor at z = 0: the description's
        meta["posture"] (straight legs without one), base upright, lowered until the lowest
        foot site touches the floor."""
        description = description or self.description()
        model = description.pinocchio_model()
        q = pin.neutral(model)
        for joint, value in description.meta.get("posture", {}).items():
            q[model.joints[model.getJointId(joint)].idx_q] = value
        data = model.createData()
        pin.framesForwardKinematics(model, data, q)
        lowest = min(data.oMf[model.getFrameId(site)].translation[2] for site in self.foot_sites)
        q[_height_index(description)] -= lowest
        return q


def _height_index(description: RobotDescription) -> int:
    """Index in q of the root body's vertical position: its free joint's z, or its slide along z."""
    index = 0
    for joint in description.bodies[0].joints:
        if joint.kind == "free":
            return index + 2
        if joint.kind == "slide" and np.allclose(joint.axis, (0.0, 0.0, 1.0)):
            return index
        index += joint.nq
    raise ValueError(f"{description.name}: the root body has no vertical degree of freedom")


ROBOTS: dict[str, Robot] = {
    robot.name: robot
    for robot in (
        Robot(
            "compass",
            compass_description,
            4,
            ("foot_a", "foot_b"),
            "hip",
            "planar compass walker, point masses (Goswami et al. 1996)",
        ),
        Robot(
            "infant-planar",
            lambda: infant_description(planar=True),
            9,
            ("left_sole", "right_sole"),
            "pelvis",
            "18-month-old's legs with MIMo's numbers, sagittal plane",
        ),
        Robot(
            "infant",
            infant_description,
            18,
            ("left_sole", "right_sole"),
            "pelvis",
            "18-month-old's legs with MIMo's numbers, 6 joints per leg",
        ),
        Robot(
            "bolt",
            bolt_description,
            12,
            ("left_sole", "right_sole"),
            "base_link",
            "ODRI Bolt (example-robot-data), 3 joints per leg",
        ),
        Robot(
            "talos_legs",
            talos_legs_description,
            18,
            ("left_sole", "right_sole"),
            "base_link",
            "PAL Talos (example-robot-data), upper body locked, 6 joints per leg",
        ),
        Robot(
            "mimo",
            mimo_description,
            22,
            ("left_sole", "right_sole"),
            "hip",
            "MIMo v1 from $MIMO_ASSETS, upper body locked, 8 joints per leg",
        ),
    )
}


def get_robot(name: str) -> Robot:
    """The robot called `name`; ValueError listing the choices for any other name."""
    if name not in ROBOTS:
        raise ValueError(f"unknown robot {name!r}; choose from {', '.join(ROBOTS)}")
    return ROBOTS[name]
