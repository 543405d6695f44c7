"""Reinforcement-learning layer, in three wings that import downwards only:

- `rl.profiles`: one learning profile per robot (plain data, the bottom of the layer);
- simulation, `rl.envs`: the gymnasium MuJoCo walking environments (registered when `rl` is
  imported), their gait phase and reward terms;
- learning, `rl.learning`: DDPG, the trainer with its configuration and run folder, evaluation,
  the four-model experiment and the virtual-gravity baseline in MuJoCo;
- faces, `rl.faces`: the command line, viewer, video, recorded rollouts, figures, demo and
  benchmarks.

faces -> learning -> envs -> profiles -> controllers/toolbox/robots, never back
(docs/ARCHITECTURE.md).
"""

from __future__ import annotations

import rl.envs  # noqa: F401  (registers the environments)
