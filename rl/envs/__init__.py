"""Simulation wing: the MuJoCo walking environments, registered with gymnasium from the robots'
profiles (`rl.profiles`) when this package is imported.

- `rl.envs.walker.WalkerEnv`: what every walking environment shares;
- `rl.envs.compass.CompassEnv` (`guidewalk/Compass-v0`) and `rl.envs.legged.LeggedEnv`
  (`guidewalk/InfantPlanar-v0`, `Infant-v0`, `Bolt-v0`, `MIMo-v0`);
- `rl.envs.gait_phase.GaitPhase`: stance/swing and (theta1, theta2, dtheta1, dtheta2) of any
  biped; `rl.envs.reward_terms`: the reward terms by name and weight;
- `rl.envs.compass_check.passive_mujoco_walk`: the MuJoCo compass against the analytic cycle.

The environments end their episodes themselves (time limit included), so no TimeLimit wrapper is
added. MIMo's needs its assets: set $MIMO_ASSETS (see `robots.mimo`).
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from rl.profiles import PROFILES

__all__ = ["ENV_IDS"]

ENV_IDS: dict[str, str] = {p.env_id: p.entry_point for p in PROFILES.values()}
"""Gymnasium id -> entry point of every environment registered here (from the profiles)."""

for _env_id, _entry_point in ENV_IDS.items():
    if _env_id not in registry:
        register(id=_env_id, entry_point=_entry_point)
