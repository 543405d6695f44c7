"""Fine-tuning: a new run whose learner starts from a trained policy (`TrainConfig.init`).

The source is another run (its best policy, else its final one), a policy file in a run
folder, or a shipped policy by name (`rl.learning.pretrained`). The new run's actor, and its
critic where the source keeps one (a learner's file does, a shipped actor-only file does not),
start as the source's, their targets equal to them; the optimisers start afresh. Its first
`learning_starts` steps act with that policy plus the run's exploration noise
(`DDPGConfig.warmup` "policy"), so the replay buffer starts with the behaviour being tuned.
The run records the source and its file's SHA-256 in config.json and provenance.json.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

from rl.learning.ddpg import DDPG
from rl.learning.policy import read_networks
from rl.learning.pretrained import pretrained, pretrained_names
from rl.learning.run_dir import RunDir
from toolbox.errors import GuidewalkError

__all__ = ["InitMismatchError", "InitSource", "find_init", "set_actor", "start_from"]


class InitMismatchError(GuidewalkError):
    """A source policy that does not fit the run: another robot, other network sizes, or a
    file that changed since the run recorded it."""


@dataclass(frozen=True)
class InitSource:
    """A policy a run starts from."""

    name: str
    """What the run records: a shipped policy's name, else the file's absolute path."""
    path: Path
    """The policy file."""
    robot: str
    """The robot it was trained on (its run's config.json)."""
    sha256: str
    """The file's SHA-256, hex."""


def find_init(source: str) -> InitSource:
    """The policy `source` names: a run folder (its best policy, else its final one), a
    policy file in a run folder, or a shipped policy's name."""
    path = Path(source)
    if path.is_dir():
        run = RunDir(path)
        if run.is_sb3():
            raise InitMismatchError(f"{path} is a Stable-Baselines3 run: its policy is not DDPG's")
        path = run / RunDir.BEST_POLICY
        if not path.exists():
            path = run / RunDir.POLICY
        name = str(path.resolve())
    elif path.is_file():
        name = str(path.resolve())
    elif source in pretrained_names():
        name, path = source, pretrained(source) / RunDir.BEST_POLICY
    else:
        raise FileNotFoundError(
            f"--init {source}: neither a run folder, a policy file nor a shipped policy "
            f"({', '.join(pretrained_names()) or 'none shipped'})"
        )
    if not path.exists():
        raise FileNotFoundError(f"--init {source}: {path.parent} holds no policy")
    robot = RunDir(path.parent).read_config()["robot"]
    return InitSource(name, path, robot, hashlib.sha256(path.read_bytes()).hexdigest())


def start_from(agent: DDPG, source: InitSource, robot: str) -> None:
    """Set `agent`'s actor (and critic, where `source` keeps one) and their targets to the
    source's; InitMismatchError, before any change, if it is another robot's or the networks'
    sizes differ."""
    if source.robot != robot:
        raise InitMismatchError(
            f"--init {source.name} is a policy of {source.robot}, this run trains {robot}"
        )
    networks = read_networks(source.path)
    theirs = (networks.obs_dim, networks.hidden, networks.act_dim)
    mine = (agent.obs_dim, agent.config.hidden, agent.act_dim)
    if theirs != mine:
        raise InitMismatchError(
            f"--init {source.name}'s actor maps {_shape(theirs)}, this run's {_shape(mine)} "
            "(other environment arguments or --net?)"
        )
    critic = agent.critic.state_dict()
    if networks.critic is not None and not _fits(networks.critic, critic):
        raise InitMismatchError(
            f"--init {source.name}'s critic does not fit this run's (--td3 differs?)"
        )
    set_actor(agent, networks.actor)
    if networks.critic is not None:
        agent.critic.load_state_dict(networks.critic)
        agent.critic_target.load_state_dict(networks.critic)


def set_actor(agent: DDPG, actor: dict) -> None:
    """Set `agent`'s actor and its target to the state dict `actor`, and, where its learner
    has a `prior_loss`, make it the prior that the loss pulls towards."""
    # load_state_dict copies into the parameters in place: those of a batch's stacks stay so
    agent.actor.load_state_dict(actor)
    agent.actor_target.load_state_dict(actor)
    if agent.config.prior_loss:  # no copy to keep in every checkpoint where nothing pulls
        agent.set_prior(actor)


def _shape(shape: tuple[int, tuple[int, ...], int]) -> str:
    obs_dim, hidden, act_dim = shape
    return f"{obs_dim} observations through {'-'.join(map(str, hidden))} to {act_dim} actions"


def _fits(state: dict, reference: dict) -> bool:
    return state.keys() == reference.keys() and all(
        state[key].shape == reference[key].shape for key in state
    )
