"""The compass walker: two straight legs with point masses, joined by a point mass at the hip.

Convention, used everywhere in guidewalk: planar motion in the x-z plane, x forward, z up. A leg's
angle is measured from the world vertical and is positive when that leg's foot is ahead (+x) of the
hip. theta1 is the stance leg, theta2 the swing leg; the state is
x = (theta1, theta2, dtheta1, dtheta2), so forward walking has dtheta1 < 0. A slope gamma >= 0
descends towards +x. Each leg carries its mass at distance `a` from the foot and `b` from the hip.

The description is the floating walker: the hip slides in x and z, and each leg hangs from the hip
on a hinge about -y, so that the hinge angle *is* the leg's absolute angle in the convention above.
Single support, heel strike and the MuJoCo model are all derived from this one tree.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

from robots.description import Body, Geom, Inertial, Joint, RobotDescription, Site

__all__ = [
    "HARNACK_START",
    "HARNACK_TORQUE_RANGE",
    "PRESETS",
    "CompassParams",
    "compass_description",
    "compass_params",
]

HARNACK_TORQUE_RANGE = (-2.0, 0.0)
"""Harnack et al.'s actuator range for both u1 (ankle) and u2 (hip) (N m)."""
HARNACK_START = (0.0, 0.0, -0.4, 2.0)
"""Harnack et al.'s start state (theta1, theta2, dtheta1, dtheta2): legs together, the stance
leg falling forward, the swing leg swinging through."""

LEG_AXIS = (0.0, -1.0, 0.0)
"""Hinge axis of both legs: rotation about -y moves a hanging foot towards +x."""


@dataclass(frozen=True)
class CompassParams:
    """Physical parameters of the compass walker (SI units)."""

    leg_mass: float
    """m: mass of each leg (kg), a point at distance `a` from the foot."""
    hip_mass: float
    """mh: point mass at the hip (kg)."""
    a: float
    """Distance from the foot to the leg mass (m)."""
    b: float
    """Distance from the leg mass to the hip (m)."""
    g: float = 9.81
    """Gravitational acceleration (m/s^2)."""

    def __post_init__(self) -> None:
        for name in ("leg_mass", "hip_mass", "a", "b", "g"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(
                    f"compass parameter {name} must be positive and finite, got {value}"
                )

    @property
    def leg_length(self) -> float:
        return self.a + self.b

    @property
    def total_mass(self) -> float:
        return self.hip_mass + 2.0 * self.leg_mass

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


PRESETS: dict[str, CompassParams] = {
    # Goswami, Thuilot & Espiau (1996): the passive walker with a stable gait on a 3-degree slope.
    "goswami": CompassParams(leg_mass=5.0, hip_mass=10.0, a=0.5, b=0.5, g=9.81),
    # Harnack et al. (CDC 2023): the actuated walker their RL rewards were derived for.
    "harnack": CompassParams(leg_mass=0.5, hip_mass=1.0, a=0.5, b=0.5, g=9.807),
}


def compass_params(preset: str = "goswami", **overrides: float) -> CompassParams:
    """A preset, with any parameter replaced by keyword (`compass_params("harnack", a=0.4)`)."""
    if preset not in PRESETS:
        raise ValueError(f"unknown compass preset {preset!r}; choose from {', '.join(PRESETS)}")
    unknown = set(overrides) - set(PRESETS[preset].as_dict())
    if unknown:
        raise ValueError(f"unknown compass parameter(s): {', '.join(sorted(unknown))}")
    return replace(PRESETS[preset], **overrides)


def _leg(name: str, params: CompassParams, rgba: tuple[float, float, float, float]) -> Body:
    length = params.leg_length
    return Body(
        name=f"leg_{name}",
        parent="hip",
        joints=(Joint(f"hip_{name}", "hinge", axis=LEG_AXIS),),
        inertial=Inertial.point(params.leg_mass, at=(0.0, 0.0, -params.b)),
        geoms=(
            Geom(
                "capsule",
                (0.02,),
                fromto=(0.0, 0.0, 0.0, 0.0, 0.0, -length),
                rgba=rgba,
                contact=False,
                name=f"leg_{name}",
            ),
            Geom("sphere", (0.02,), pos=(0.0, 0.0, -length), rgba=rgba, name=f"foot_{name}"),
        ),
        sites=(Site(f"foot_{name}", (0.0, 0.0, -length)),),
    )


def compass_description(params: CompassParams | None = None) -> RobotDescription:
    """The floating compass walker: q = (hip x, hip z, leg a angle, leg b angle)."""
    params = params or PRESETS["goswami"]
    hip = Body(
        name="hip",
        parent=None,
        joints=(
            Joint("hip_x", "slide", axis=(1.0, 0.0, 0.0)),
            Joint("hip_z", "slide", axis=(0.0, 0.0, 1.0)),
        ),
        inertial=Inertial.point(params.hip_mass),
        geoms=(Geom("sphere", (0.05,), rgba=(0.85, 0.45, 0.1, 1.0), contact=False, name="hip"),),
    )
    return RobotDescription(
        name="compass",
        bodies=(
            hip,
            _leg("a", params, (0.2, 0.4, 0.8, 1.0)),
            _leg("b", params, (0.8, 0.3, 0.3, 1.0)),
        ),
        gravity=(0.0, 0.0, -params.g),
        meta={"params": params},
    )
