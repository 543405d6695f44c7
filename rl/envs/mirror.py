"""Left-right mirror maps of a jointed biped's observation and action, from its MuJoCo model.

Reflecting the world through the sagittal (x-z) plane maps a walking state onto the state of
the same robot with its legs' roles exchanged. A policy of a symmetric gait is equivariant under
it: pi(M_s s) = M_a pi(s). The trainer uses the maps to add every transition's mirror image to
the replay buffer (Mittal et al. 2024, "Symmetry considerations for learning task symmetric robot
policies": augmentation with mirrored samples), which Yu, Turk & Liu 2018 found makes learned
gaits symmetric as their mirror loss does.

Each joint maps onto its partner (the joint whose name swaps "left" and "right", or itself),
with a sign from its axis: under the reflection a hinge's axis, a pseudo-vector, becomes
(-ax, ay, -az), a slide's axis (ax, -ay, az); the sign is +1 when the partner's axis is that
image and -1 when it is its opposite (a free joint: y position, x and z rotation flip).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

__all__ = ["Mirror", "joint_mirror"]

_FREE, _SLIDE, _HINGE = (
    int(mujoco.mjtJoint.mjJNT_FREE),
    int(mujoco.mjtJoint.mjJNT_SLIDE),
    int(mujoco.mjtJoint.mjJNT_HINGE),
)


@dataclass(frozen=True)
class Mirror:
    """mirrored = values[perm] * sign, for the observation and the action."""

    obs_perm: NDArray[np.intp]
    obs_sign: NDArray[np.float32]
    act_perm: NDArray[np.intp]
    act_sign: NDArray[np.float32]

    def obs(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        return obs[..., self.obs_perm] * self.obs_sign

    def action(self, action: NDArray[np.float32]) -> NDArray[np.float32]:
        return action[..., self.act_perm] * self.act_sign


def _partner(name: str) -> str:
    for a, b in (("left", "right"), ("right", "left")):
        if a in name:
            return name.replace(a, b)
    return name


def joint_mirror(model: mujoco.MjModel) -> tuple[NDArray[np.intp], NDArray[np.float64], ...]:
    """(qpos perm, qpos sign, qvel perm, qvel sign) of the reflection through the x-z plane;
    ValueError for a joint whose partner's axis is not its mirror image."""
    qpos_perm, qvel_perm = np.arange(model.nq), np.arange(model.nv)
    qpos_sign, qvel_sign = np.ones(model.nq), np.ones(model.nv)
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(model.njnt)]
    for j, name in enumerate(names):
        kind, qadr, vadr = int(model.jnt_type[j]), model.jnt_qposadr[j], model.jnt_dofadr[j]
        if kind == _FREE:
            qpos_sign[qadr : qadr + 7] = (1, -1, 1, 1, -1, 1, -1)  # x -y z, w -qx qy -qz
            qvel_sign[vadr : vadr + 6] = (1, -1, 1, -1, 1, -1)  # v: x -y z, omega: -x y -z
            continue
        if kind not in (_HINGE, _SLIDE):
            raise ValueError(f"joint {name}: only free, hinge and slide joints can be mirrored")
        partner = _partner(name)
        if partner not in names:
            raise ValueError(f"joint {name} has no partner {partner} to mirror onto")
        p = names.index(partner)
        axis = model.jnt_axis[j]
        image = (
            np.array([-axis[0], axis[1], -axis[2]])
            if kind == _HINGE
            else np.array([axis[0], -axis[1], axis[2]])
        )
        if np.allclose(model.jnt_axis[p], image, atol=1e-9):
            sign = 1.0
        elif np.allclose(model.jnt_axis[p], -image, atol=1e-9):
            sign = -1.0
        else:
            raise ValueError(f"joint {partner}'s axis is not the mirror image of {name}'s")
        qpos_perm[qadr] = model.jnt_qposadr[p]
        qvel_perm[vadr] = model.jnt_dofadr[p]
        qpos_sign[qadr] = qvel_sign[vadr] = sign
    return qpos_perm, qpos_sign, qvel_perm, qvel_sign
