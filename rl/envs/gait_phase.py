"""theta1 and theta2 of any biped in MuJoCo: which leg stands, and the compass-walker angles of
both legs, so that the orthant automaton can read every robot's gait.

A leg's angle is the sagittal angle, from the world vertical, of the vector from its hip point to
its foot point, positive when the foot is ahead (+x) of the hip: atan2(dx, -dz) in the world x-z
plane (robots walk along +x). theta1 is the stance leg, theta2 the swing leg, and the rates are
those of the same angles, computed from the points' velocities (no finite differences).

Stance is the leg whose foot touches the ground. When both feet touch, or neither, the previous
assignment is kept, except at the swing foot's touch-down (it touches now and did not at the
previous update), where the legs swap, as at the compass walker's heel strike. Each foot's time
off the ground is counted in updates, so that a touch-down says how long its swing lasted
(`swing_updates`): a foot that chatters on the ground "steps" with swings of one update. Feet
pinned to the ground (the compass) touch nothing, and swing from one heel strike to the next.

Everything is read from sensors that `add_gait_sensors` writes into the model's MJCF, in one
read: world positions and velocities of the points (frame sensors), and foot contact (touch
sensors: a foot touches when the ground pushes on it). Update after mj_step1 (or mj_forward) of
the current state, which computes the position and velocity sensors; mj_step alone leaves those
of the state before its last integration. The touch sensors, computed with the contact forces,
are those of the last physics substep.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

__all__ = ["GaitPhase", "add_gait_sensors"]

State = tuple[float, float, float, float]
TOUCH_MARGIN = 0.001
"""How much (m) a touch site is larger than its foot geom, so that it holds every contact point."""


def add_gait_sensors(
    root: ET.Element,
    hip_bodies: Sequence[str],
    foot_sites: Sequence[str],
    foot_geoms: Sequence[Sequence[str]],
) -> None:
    """Add to an MJCF tree the sensors `GaitPhase` reads: world position and linear velocity of
    each leg's foot site and of its hip body's origin (12 values per leg), then a touch sensor
    per foot geom, on a site of the geom's shape enlarged by 1 mm, that sums the normal forces
    of the contacts on it."""
    sensor = root.find("sensor")
    if sensor is None:
        sensor = ET.SubElement(root, "sensor")
    for leg, (hip, foot) in enumerate(zip(hip_bodies, foot_sites, strict=True)):
        for kind, objtype, name in (
            ("framepos", "site", foot),
            ("framelinvel", "site", foot),
            ("framepos", "xbody", hip),
            ("framelinvel", "xbody", hip),
        ):
            ET.SubElement(
                sensor, kind, objtype=objtype, objname=name, name=f"gait{leg}_{objtype}_{kind}"
            )
    parents = {child: parent for parent in root.iter() for child in parent}
    geoms = {g.get("name"): g for g in root.iter("geom") if g.get("name")}
    for leg, names in enumerate(foot_geoms):
        for name in names:
            if name not in geoms:
                raise ValueError(f"the MJCF has no geom called {name!r}")
            geom = geoms[name]
            site = ET.SubElement(
                parents[geom],
                "site",
                name=f"touch_{name}",
                type=geom.get("type", "sphere"),
                rgba="0 0 0 0",
            )
            size = [float(v) + TOUCH_MARGIN for v in geom.get("size", "0.01").split()]
            site.set("size", " ".join(repr(v) for v in size))
            for attribute in ("pos", "quat", "fromto"):
                if geom.get(attribute) is not None:
                    site.set(attribute, geom.get(attribute))
            ET.SubElement(sensor, "touch", site=f"touch_{name}", name=f"gait{leg}_touch_{name}")


def _leg(s: list[float], i: int) -> tuple[float, float]:
    """(angle, rate) of the hip-to-foot vector from sensor values s[i : i + 12]."""
    dx, dz = s[i] - s[i + 6], s[i + 2] - s[i + 8]
    vx, vz = s[i + 3] - s[i + 9], s[i + 5] - s[i + 11]
    # theta = atan2(dx, -dz), so dtheta = (dx vz - dz vx) / (dx^2 + dz^2).
    return math.atan2(dx, -dz), (dx * vz - dz * vx) / (dx * dx + dz * dz)


class GaitPhase:
    """Stance/swing assignment and (theta1, theta2, dtheta1, dtheta2) of a two-legged robot.

    Parameters
    ----------
    model
        The compiled MuJoCo model, with the sensors of `add_gait_sensors` (which name the hip
        bodies, foot sites and foot geoms of leg 0 and leg 1).
    stance
        The leg (0 or 1) that stands at the start.
    """

    __slots__ = (
        "_adr",
        "_count",
        "_feet",
        "airborne",
        "contacts",
        "stance",
        "state",
        "swing_updates",
        "touchdowns",
        "values",
    )

    def __init__(self, model: mujoco.MjModel, stance: int = 0) -> None:
        first = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, "gait0_site_framepos")
        if first < 0:
            raise ValueError("the model lacks the gait sensors: build it with add_gait_sensors")
        self._adr = int(model.sensor_adr[first])
        touch: list[list[int]] = [[], []]
        for i in range(model.nsensor):
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SENSOR, i) or ""
            if name.startswith(("gait0_touch_", "gait1_touch_")):
                touch[int(name[4])].append(int(model.sensor_adr[i]) - self._adr)
        if not (touch[0] and touch[1]):
            raise ValueError("the model lacks the feet's touch sensors (add_gait_sensors)")
        self._count = 1 + max(touch[0] + touch[1])
        first0, first1 = min(touch[0]), min(touch[1])
        if sorted(touch[0] + touch[1]) != list(range(first0, self._count)) or first1 < first0:
            raise ValueError("the touch sensors must follow the frame sensors, leg 0 first")
        self._feet = (slice(first0, first1), slice(first1, self._count))
        self.stance = stance
        self.contacts = (False, False)
        self.state: State = (0.0, 0.0, 0.0, 0.0)
        self.values: list[float] = [0.0] * self._count
        self.touchdowns = 0
        self.airborne = [0, 0]
        """Per foot, the updates since it last touched the ground that the other foot spent on
        it (0 while it touches): how long it swung. A flight, both feet off, is no swing, so
        the feet of a two-footed hop land having swung 0."""
        self.swing_updates = 0
        """At the last touch-down, the updates its foot had swung (`airborne`; 0 if it had not
        left the ground: a swap because the stance foot lifted)."""

    def state_dict(self) -> dict[str, Any]:
        return {
            "stance": self.stance,
            "contacts": list(self.contacts),
            "state": list(self.state),
            "values": list(self.values),
            "touchdowns": self.touchdowns,
            "airborne": list(self.airborne),
            "swing_updates": self.swing_updates,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.stance, self.touchdowns = int(state["stance"]), int(state["touchdowns"])
        self.contacts = tuple(state["contacts"])
        self.state = tuple(state["state"])
        self.values = list(state["values"])
        self.airborne = list(state["airborne"])
        self.swing_updates = int(state["swing_updates"])

    def sensors(self, data: mujoco.MjData) -> NDArray[np.float64]:
        """The view of `data.sensordata` that `reset` and `update` read: take it once per
        MjData, not every step."""
        return data.sensordata[self._adr : self._adr + self._count]

    def reset(self, sensors: NDArray[np.float64], stance: int = 0) -> State:
        """Start an episode with `stance` standing; returns the state. Needs the touch sensors
        evaluated (mj_forward does)."""
        self.stance = stance
        self.touchdowns = 0
        self.swing_updates = 0
        self.values = sensors.tolist()
        self.contacts = self._contacts()
        self.airborne = [0 if touches else 1 for touches in self.contacts]
        self.state = self._angles()
        return self.state

    def _contacts(self) -> tuple[bool, bool]:
        s, (foot0, foot1) = self.values, self._feet
        return sum(s[foot0]) > 0.0, sum(s[foot1]) > 0.0  # touch sensors read >= 0

    def update(self, sensors: NDArray[np.float64], touchdown: bool | None = None) -> bool:
        """Update contacts, stance and state from `sensors` (`self.sensors(data)`) after a
        control step; True at a touch-down swap.

        A foot touches when its touch sensors felt a normal force in the last physics step. An
        environment that detects the swing foot's touch-down itself (the pinned compass) passes
        `touchdown`, which then decides the swap instead of the contact rule."""
        self.values = sensors.tolist()
        contacts = self._contacts()
        stance, swing = self.stance, 1 - self.stance
        if touchdown is None:
            swapped = contacts[swing] and (not contacts[stance] or not self.contacts[swing])
        else:
            swapped = touchdown
        if swapped:
            self.stance = swing
            self.touchdowns += 1
            self.swing_updates = self.airborne[swing]
        air = self.airborne
        if touchdown is None:
            self.airborne = [
                0 if contacts[0] else air[0] + contacts[1],
                0 if contacts[1] else air[1] + contacts[0],
            ]
        else:  # pinned feet touch nothing: the swing foot swings from one heel strike to the next
            swing = 1 - self.stance
            self.airborne = [0, 0]
            self.airborne[swing] = 1 if swapped else air[swing] + 1
        self.contacts = contacts
        self.state = self._angles()
        return swapped

    def foot_position(self, leg: int) -> tuple[float, float, float]:
        """World position of a leg's foot point at the last update."""
        i = 12 * leg
        return self.values[i], self.values[i + 1], self.values[i + 2]

    def hip_position(self, leg: int) -> tuple[float, float, float]:
        """World position of a leg's hip point at the last update."""
        i = 12 * leg + 6
        return self.values[i], self.values[i + 1], self.values[i + 2]

    def _angles(self) -> State:
        s = self.values
        stance = 12 * self.stance
        theta1, rate1 = _leg(s, stance)
        theta2, rate2 = _leg(s, 12 - stance)
        return theta1, theta2, rate1, rate2
