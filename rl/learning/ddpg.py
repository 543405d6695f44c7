"""DDPG (Lillicrap et al. 2015) in one file, with TD3's refinements (Fujimoto et al. 2018) as
options, on the CPU.

A deterministic tanh actor mu(s) in [-1, 1]^n and a critic Q(s, a) learn off-policy from a
replay buffer: the critic regresses on r + gamma (1 - terminated) Q'(s', mu'(s')) from slowly
tracking (Polyak) target networks mu', Q', and the actor climbs Q(s, mu(s)). Exploration adds
Gaussian or Ornstein-Uhlenbeck noise to mu(s). Defaults follow the TD3 paper's re-tuned DDPG and
Stable-Baselines3 (SB3); each `DDPGConfig` field says where its default comes from.

Standalone, like SB3::

    agent = DDPG(env, DDPGConfig(hidden=(64, 64)), seed=0).learn(10_000)
    action, _ = agent.predict(obs)

From a trainer, one environment step at a time::

    action = agent.act(obs, explore=True)
    next_obs, reward, terminated, truncated, info = env.step(action)
    losses = agent.observe(obs, action, reward, next_obs, terminated, truncated)

`observe` = `store` (replay buffer, noise reset at episode ends) + the gradient steps that are
due (`update`, one each). `state_dict()` / `load_state_dict()` checkpoint everything that
decides what comes next (networks, targets, optimisers, buffer, noise, random generators,
counters), so a resumed run is bit-identical on the CPU; `save` / `DDPG.load` write and read a
file. `DDPGBatch` trains K agents (seeds) of one config together, each as it would alone, on
one set of stacked networks (`rl.learning.ddpg_kernels`); its `run` is the one training loop,
of `learn` and of the trainer alike, each agent's environment behind a `Stepper`. The
environment's action space must be Box(-1, 1) (gymnasium's `RescaleAction` wraps one that is
not). Randomness comes only from the agent's own numpy and torch generators.

The update is written here with autograd and torch.optim.Adam. By default it runs instead
through the hand-written kernels of `rl.learning.ddpg_kernels`, which compute the same without
autograd's bookkeeping: on small networks that is what makes it several times faster than
SB3's. `DDPGConfig(kernels=False)` runs the autograd version, the reference that the tests
compare the kernels with.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Mapping, Sequence
from contextlib import nullcontext
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Literal, Protocol, Self

import gymnasium as gym
import numpy as np
import torch
import torch.nn.functional as F
from gymnasium.spaces import Box
from numpy.typing import ArrayLike, NDArray
from torch import Tensor, nn
from tqdm import tqdm

from rl.envs.mirror import Mirror
from rl.learning.ddpg_kernels import FusedAdam, KernelSteps, check_mirror_maps
from rl.learning.timings import Timings

__all__ = [
    "DDPG",
    "MLP",
    "DDPGBatch",
    "DDPGConfig",
    "GaussianNoise",
    "OrnsteinUhlenbeckNoise",
    "ReplayBuffer",
    "Stepper",
]


@dataclass(frozen=True)
class DDPGConfig:
    """Hyperparameters of `DDPG`; `DDPGConfig.td3()` switches TD3's three refinements on."""

    hidden: tuple[int, ...] = (64, 64)
    """Hidden ReLU layer widths of actor and critic: 64-64, which suits this project's tasks
    (the compass, Pendulum) and trains every robot's runs; Lillicrap's 400-300 is also the TD3
    paper's and SB3's default (and `bench train`'s), (256, 256) TD3's later code."""
    action_layer: int = 0
    """Index of the critic's hidden layer whose input the action joins: 0 concatenates it with
    the observation (TD3's "our DDPG", SB3; the default), 1 is Lillicrap's second layer."""
    final_init: float | None = 3e-3
    """Final layers of actor and critic start in U[-final_init, final_init] (Lillicrap), so
    that the first actions and Q-values are near 0 and tanh is not saturated; None keeps the
    fan-in init of the other layers (TD3, SB3)."""
    actor_lr: float = 1e-3
    """Adam step size of the actor: TD3's re-tuned DDPG and SB3 (Lillicrap: 1e-4)."""
    critic_lr: float = 1e-3
    """Adam step size of the critic: Lillicrap, TD3 and SB3 alike."""
    critic_weight_decay: float = 0.0
    """L2 weight decay of the critic (Adam's, on all its parameters): 0 as in TD3 and SB3;
    Lillicrap used 1e-2."""
    gamma: float = 0.99
    """Discount factor: Lillicrap, TD3 and SB3."""
    tau: float = 0.005
    """Polyak rate, target <- (1 - tau) target + tau online: TD3 and SB3 (Lillicrap: 1e-3)."""
    batch_size: int = 256
    """Minibatch size: SB3 (TD3's re-tuned DDPG: 100, Lillicrap: 64)."""
    buffer_size: int = 1_000_000
    """Replay capacity in transitions: Lillicrap, TD3 and SB3."""
    learning_starts: int = 100
    """Environment steps of uniformly random actions, and without updates, before learning:
    SB3's DDPG default (TD3's paper: 1000 to 10000)."""
    warmup: Literal["uniform", "policy"] = "uniform"
    """The actions of those first `learning_starts` steps: "uniform" random (SB3), or "policy",
    mu(s) plus the exploration noise (Lillicrap's DDPG has no warm-up of its own), which a run
    fine-tuned from a policy takes so that its buffer starts with that policy's behaviour."""
    train_freq: int = 1
    """Update every train_freq environment steps: 1, as in Lillicrap, TD3 and SB3."""
    gradient_steps: int = 1
    """Gradient steps per update: 1, so one gradient step per environment step by default."""
    noise: Literal["gaussian", "ou"] = "gaussian"
    """Exploration noise: "gaussian" (TD3, who found OU no better) or "ou" (Lillicrap)."""
    gaussian_sigma: float = 0.1
    """Standard deviation of the Gaussian noise, in action units: TD3."""
    ou_theta: float = 0.15
    """Mean-reversion rate of the Ornstein-Uhlenbeck noise: Lillicrap."""
    ou_sigma: float = 0.2
    """Scale of the Ornstein-Uhlenbeck noise's increments: Lillicrap."""
    ou_dt: float = 1.0
    """Time step of the Ornstein-Uhlenbeck noise: 1 per environment step as in Lillicrap's
    rllab code (SB3's OrnsteinUhlenbeckActionNoise uses 1e-2, a 100 times slower process)."""
    twin_critics: bool = False
    """TD3's clipped double Q: two critics, the target takes the smaller. Off: DDPG."""
    target_policy_noise: float = 0.0
    """TD3's target policy smoothing: std of the noise on mu'(s') in the target (TD3: 0.2);
    0 turns it off (DDPG)."""
    target_noise_clip: float = 0.5
    """Clip of the target policy noise: TD3."""
    policy_delay: int = 1
    """Actor and target updates once every policy_delay critic updates (TD3: 2; DDPG: 1)."""
    actor_start: int = 0
    """Critic updates before the actor's first: 0 (DDPG, TD3, SB3). A run that fine-tunes a
    policy lets its new critic learn that policy's values first, as the critic's gradient
    would otherwise move the actor at random (the targets track all along)."""
    prior_loss: float = 0.0
    """Weight w of a pull towards a prior actor mu_0 (`DDPG.set_prior`: the policy a run
    fine-tunes), w mean_batch|Q| mean_batch |mu(s) - mu_0(s)|^2 on the actor, scaled by the
    critic's values as in TD3+BC (Fujimoto & Gu 2021, whose alpha = 2.5 is w = 0.4), so
    that the weight does not depend on the reward's scale; 0, or no prior, turns it off."""
    torch_threads: int | None = 1
    """torch.set_num_threads at construction (a process-wide setting): 1 measured fastest on
    this project's 2-core machine; None leaves torch's setting alone."""
    flush_denormal: bool | None = True
    """torch.set_flush_denormal at construction: True treats floats below 1.2e-38 as 0 in all
    of the thread's arithmetic (MuJoCo's too; p+or's 100k-step compass run, seed 0, gave the
    same learning curve either way). Tiny gradients early in training otherwise make the CPU's
    arithmetic many times slower: at 400-300 on InfantPlanar-v0, Adam's step took 0.6 ms
    instead of 0.1 ms, and training ran 124.6 instead of 152.4 steps/s (SB3's DDPG: 89.9 and
    97.7). None leaves torch's setting alone."""
    mirror_loss: float = 0.0
    """Weight w of Yu, Turk & Liu's (2018) mirror-symmetry loss on the actor,
    w mean_batch |mu(s) - M_a mu(M_s s)|^2 with the environment's left-right mirror maps
    (`rl.envs.mirror`): it asks the policy itself to be symmetric, where mirrored transitions
    in the buffer only give the critic both sides. They use w = 4; 0 turns it off."""
    mirror_loss_start: int = 0
    """Environment steps before which the mirror loss is off: a learner may find a gait first
    and be made symmetric then (with the loss from the start, 3 of 5 infant seeds never
    walked; infant_planar.md, "Against the bounce")."""
    kernels: bool = True
    """Hand-written kernels (`rl.learning.ddpg_kernels`) for the update and `act`; False runs
    the same update with torch autograd and torch.optim.Adam (the same Adam: eps after the
    bias-corrected square root, L2 weight decay), slower, as the reference."""

    def __post_init__(self) -> None:
        if not self.hidden or min(self.hidden) < 1:
            raise ValueError(f"hidden needs at least one positive width, got {self.hidden}")
        if not 0 <= self.action_layer < len(self.hidden):
            raise ValueError(f"action_layer must index one of {len(self.hidden)} hidden layers")
        positive = ("batch_size", "buffer_size", "train_freq", "gradient_steps", "policy_delay")
        for name in positive:
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be at least 1, got {getattr(self, name)}")
        if not 0.0 <= self.tau <= 1.0 or not 0.0 <= self.gamma <= 1.0:
            raise ValueError(f"tau and gamma must lie in [0, 1], got {self.tau}, {self.gamma}")
        if self.warmup not in ("uniform", "policy"):
            raise ValueError(f'warmup must be "uniform" or "policy", got {self.warmup!r}')
        if self.noise not in ("gaussian", "ou"):
            raise ValueError(f'noise must be "gaussian" or "ou", got {self.noise!r}')
        if not (math.isfinite(self.mirror_loss) and self.mirror_loss >= 0.0):
            raise ValueError(f"mirror_loss must be >= 0 and finite, got {self.mirror_loss}")
        if self.mirror_loss_start < 0:
            raise ValueError(f"mirror_loss_start must be >= 0, got {self.mirror_loss_start}")
        if self.actor_start < 0:
            raise ValueError(f"actor_start must be >= 0, got {self.actor_start}")
        if not (math.isfinite(self.prior_loss) and self.prior_loss >= 0.0):
            raise ValueError(f"prior_loss must be >= 0 and finite, got {self.prior_loss}")

    @classmethod
    def td3(cls, **overrides: Any) -> DDPGConfig:
        """TD3 (Fujimoto et al. 2018): twin critics, target smoothing 0.2 (clip 0.5), policy
        delay 2, on top of this DDPG; `overrides` change any field."""
        td3 = {"twin_critics": True, "target_policy_noise": 0.2, "policy_delay": 2}
        return cls(**{**td3, **overrides})


class ReplayBuffer:
    """Ring buffer of transitions in preallocated float32 arrays, sampled uniformly with
    replacement into preallocated tensors (valid until the next `sample`).

    It keeps nonterminal = 1 - terminated, not a done flag: an episode cut by a time limit
    (truncated) still bootstraps from its next observation; only a terminal state does not.
    """

    FIELDS = ("obs", "actions", "rewards", "next_obs", "nonterminal")

    def __init__(self, capacity: int, obs_dim: int, act_dim: int, batch_size: int) -> None:
        self.capacity = capacity
        self.obs = np.zeros((capacity, obs_dim), np.float32)
        self.actions = np.zeros((capacity, act_dim), np.float32)
        self.rewards = np.zeros((capacity, 1), np.float32)
        self.next_obs = np.zeros((capacity, obs_dim), np.float32)
        self.nonterminal = np.zeros((capacity, 1), np.float32)
        self.pos = 0
        """Row the next transition goes to."""
        self.size = 0
        """Transitions held (at most capacity)."""
        self.added = 0
        """Transitions added in the buffer's life, a clear included: transition n (from 0) of
        those held is in row (pos - (added - n)) mod capacity, by which a run folder's replay
        log (`rl.learning.replay_log`) knows which rows are new since its last write."""
        arrays = [getattr(self, name) for name in self.FIELDS]
        self._views = [torch.from_numpy(a) for a in arrays]
        self._batch = tuple(torch.empty(batch_size, a.shape[1]) for a in arrays)

    def add(
        self,
        obs: ArrayLike,
        action: ArrayLike,
        reward: float,
        next_obs: ArrayLike,
        terminated: bool,
    ) -> None:
        """Store one transition, overwriting the oldest once full."""
        i = self.pos
        self.obs[i] = obs
        self.actions[i] = action
        self.rewards[i] = reward
        self.next_obs[i] = next_obs
        self.nonterminal[i] = 0.0 if terminated else 1.0
        self.pos = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)
        self.added += 1

    def clear(self) -> None:
        """Forget every transition (the arrays stay allocated)."""
        self.pos = self.size = 0

    def sample(
        self, rng: np.random.Generator, out: Sequence[Tensor] | None = None
    ) -> Sequence[Tensor]:
        """(obs, actions, rewards, next_obs, nonterminal), batch_size rows drawn with `rng`,
        into `out` if given (a batch of learners' slices of its stacked minibatch)."""
        if self.size == 0:
            raise RuntimeError("cannot sample an empty replay buffer")
        out = self._batch if out is None else out
        index = torch.from_numpy(rng.integers(0, self.size, len(out[0])))
        for view, rows in zip(self._views, out, strict=True):
            torch.index_select(view, 0, index, out=rows)
        return out

    def state_dict(self) -> dict[str, Any]:
        """Copies of the filled rows (as tensors, which torch.save stores natively), pos, size,
        added."""
        rows = {name: torch.tensor(getattr(self, name)[: self.size]) for name in self.FIELDS}
        return {**rows, "pos": self.pos, "size": self.size, "added": self.added}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if state["size"] > self.capacity:
            raise ValueError(f"{state['size']} transitions do not fit in {self.capacity}")
        for name in self.FIELDS:
            getattr(self, name)[: state["size"]] = state[name].numpy()
        self.pos, self.size, self.added = state["pos"], state["size"], state["added"]


class GaussianNoise:
    """Independent N(0, sigma^2) on every action and step: TD3's exploration noise."""

    def __init__(self, sigma: float, size: int, rng: np.random.Generator) -> None:
        self.sigma, self.size, self.rng = sigma, size, rng

    def __call__(self) -> NDArray[np.float32]:
        return self.sigma * self.rng.standard_normal(self.size, dtype=np.float32)

    def reset(self) -> None:
        """Nothing to forget between episodes (the interface `OrnsteinUhlenbeckNoise` needs)."""

    def state_dict(self) -> dict[str, Any]:
        return {}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        pass


class OrnsteinUhlenbeckNoise:
    """x <- x - theta x dt + sigma sqrt(dt) N(0, 1) from x = 0 at each episode start:
    Lillicrap's temporally correlated noise, which explores physical systems with inertia
    further than white noise of the same size. Its stationary std is
    sigma sqrt(dt / (1 - (1 - theta dt)^2)), e.g. 0.38 for theta 0.15, sigma 0.2, dt 1."""

    def __init__(
        self, theta: float, sigma: float, size: int, rng: np.random.Generator, dt: float = 1.0
    ) -> None:
        self.decay = 1.0 - theta * dt
        self.scale = sigma * math.sqrt(dt)
        self.size, self.rng = size, rng
        self.x = np.zeros(size, np.float32)

    def __call__(self) -> NDArray[np.float32]:
        self.x = self.decay * self.x + self.scale * self.rng.standard_normal(
            self.size, dtype=np.float32
        )
        return self.x.copy()

    def reset(self) -> None:
        self.x = np.zeros(self.size, np.float32)

    def state_dict(self) -> dict[str, Any]:
        return {"x": torch.tensor(self.x)}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.x = state["x"].numpy().copy()


def _linear(
    n_in: int, n_out: int, generator: torch.Generator, bound: float | None = None
) -> nn.Linear:
    """A Linear layer in U[-bound, bound], by default Lillicrap's fan-in bound 1/sqrt(n_in)
    (also torch's default distribution), drawn from `generator`: `skip_init` leaves torch's
    global generator untouched."""
    layer = nn.utils.skip_init(nn.Linear, n_in, n_out)
    bound = 1.0 / math.sqrt(n_in) if bound is None else bound
    with torch.no_grad():
        layer.weight.uniform_(-bound, bound, generator=generator)
        layer.bias.uniform_(-bound, bound, generator=generator)
    return layer


class MLP(nn.Module):
    """Linear layers with ReLUs between them and an optional tanh on the output: the actor
    (obs -> tanh -> action) or a Q-network ((obs, action) -> Q, the action, `extra`, joining
    the input of hidden layer `join`).

    `forward` is the ordinary autograd version; with `DDPGConfig.kernels` training runs the same
    network through `rl.learning.ddpg_kernels.FixedBatchPass` instead.
    """

    def __init__(
        self,
        n_in: int,
        hidden: tuple[int, ...],
        n_out: int,
        generator: torch.Generator,
        final_init: float | None = None,
        n_extra: int = 0,
        join: int = 0,
        tanh: bool = False,
    ) -> None:
        super().__init__()
        widths = (n_in, *hidden, n_out)
        self.n_extra, self.join, self.tanh = n_extra, join, tanh
        self.layers = nn.ModuleList(
            _linear(widths[i] + (n_extra if i == join else 0), widths[i + 1], generator)
            for i in range(len(hidden))
        )
        self.layers.append(_linear(widths[-2], n_out, generator, final_init))

    def forward(self, x: Tensor, extra: Tensor | None = None) -> Tensor:
        last = len(self.layers) - 1
        for i, layer in enumerate(self.layers):
            if i == self.join and self.n_extra:
                x = torch.cat((x, extra), dim=-1)
            # F.linear is nn.Linear's forward, without a module call's hooks around it
            x = F.linear(x, layer.weight, layer.bias)
            if i < last:
                x = torch.relu(x)
        return torch.tanh(x) if self.tanh else x

    @torch.no_grad()
    def on_array(self, x: ArrayLike) -> NDArray[np.float32]:
        """`forward` of one input or a batch given as an array, without autograd (or module
        hooks: evaluation calls it every control step)."""
        return self.forward(torch.as_tensor(x, dtype=torch.float32)).numpy()


Callback = Callable[["DDPG", dict[str, Any]], bool | None]
"""Called by `DDPG.learn` after every environment step with the agent and the step's info
dict; returning False stops training."""


class DDPG:
    """DDPG with optional TD3 refinements, on one gymnasium environment (or its spaces).

    Parameters
    ----------
    env_or_spaces
        A gymnasium env (needed by `learn`) or (observation_space, action_space): 1-D Boxes,
        the action space Box(-1, 1).
    config
        Hyperparameters; `DDPGConfig()` by default.
    seed
        Seeds the agent's numpy and torch generators (network init, exploration, sampling,
        target noise) and the env's first reset in `learn`.
    mirror
        The left-right mirror maps of the mirror-symmetry loss (`config.mirror_loss`); by
        default the env's (`env.unwrapped.mirror()`), which the walking environments of the
        jointed bipeds give.
    """

    def __init__(
        self,
        env_or_spaces: gym.Env | tuple[Box, Box],
        config: DDPGConfig | None = None,
        seed: int = 0,
        mirror: Mirror | None = None,
    ) -> None:
        self.config = c = DDPGConfig() if config is None else config
        if isinstance(env_or_spaces, gym.Env):
            self.env: gym.Env | None = env_or_spaces
            obs_space, act_space = env_or_spaces.observation_space, env_or_spaces.action_space
        else:
            self.env = None
            obs_space, act_space = env_or_spaces
        if not (isinstance(obs_space, Box) and len(obs_space.shape) == 1):
            raise ValueError(f"the observation space must be a 1-D Box, got {obs_space}")
        if not (
            isinstance(act_space, Box)
            and len(act_space.shape) == 1
            and np.all(act_space.low == -1.0)
            and np.all(act_space.high == 1.0)
        ):
            raise ValueError(f"the action space must be a 1-D Box(-1, 1), got {act_space}")
        if c.mirror_loss and mirror is None:
            maps = getattr(getattr(self.env, "unwrapped", None), "mirror", None)
            mirror = None if maps is None else maps()
        self.mirror = mirror if c.mirror_loss else None
        """The mirror maps of the mirror-symmetry loss, None without it (an agent loaded to
        act needs none; `update` refuses to learn without them)."""
        if c.torch_threads is not None:
            torch.set_num_threads(c.torch_threads)
        if c.flush_denormal is not None:
            torch.set_flush_denormal(c.flush_denormal)
        self.observation_space, self.action_space = obs_space, act_space
        self.obs_dim, self.act_dim = obs_space.shape[0], act_space.shape[0]
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        """Draws warm-up actions, exploration noise and minibatch indices."""
        self.generator = torch.Generator().manual_seed(seed)
        """Draws initial weights and target policy noise."""

        hidden = c.hidden
        self.actor = MLP(
            self.obs_dim, hidden, self.act_dim, self.generator, c.final_init, tanh=True
        )
        self.critic = nn.ModuleList(
            MLP(self.obs_dim, hidden, 1, self.generator, c.final_init, self.act_dim, c.action_layer)
            for _ in range(2 if c.twin_critics else 1)
        )
        """One Q-network (DDPG) or two (TD3's twin critics)."""
        self.actor_target = copy.deepcopy(self.actor).requires_grad_(False)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)
        self._online = [*self.actor.parameters(), *self.critic.parameters()]
        self._targets = [*self.actor_target.parameters(), *self.critic_target.parameters()]
        adam = FusedAdam if c.kernels else torch.optim.Adam  # FusedAdam: the same step, one call
        self.actor_optimizer = adam(self.actor.parameters(), lr=c.actor_lr)
        self.critic_optimizer = adam(
            self.critic.parameters(), lr=c.critic_lr, weight_decay=c.critic_weight_decay
        )
        self.buffer = ReplayBuffer(c.buffer_size, self.obs_dim, self.act_dim, c.batch_size)
        self.noise: GaussianNoise | OrnsteinUhlenbeckNoise = (
            GaussianNoise(c.gaussian_sigma, self.act_dim, self.rng)
            if c.noise == "gaussian"
            else OrnsteinUhlenbeckNoise(c.ou_theta, c.ou_sigma, self.act_dim, self.rng, c.ou_dt)
        )
        self.num_timesteps = 0
        """Transitions stored so far."""
        self.n_updates = 0
        """Gradient steps of the critic so far."""
        self.prior: MLP | None = None
        """The actor that `DDPGConfig.prior_loss` pulls towards (`set_prior`), if any."""
        self._obs: NDArray[np.float32] | None = None
        self.index = 0
        """This agent's row in its kernels' stacks (0 alone; its place in a `DDPGBatch`)."""
        self._kernels: KernelSteps | None = KernelSteps([self]) if c.kernels else None
        """The hand-written versions of `act`'s forward pass, `td_target` and `update`, on this
        agent alone or on its `DDPGBatch`, or None to run those with autograd."""

    # -- acting -------------------------------------------------------------------------------

    def act(
        self, obs: ArrayLike, explore: bool, mu: NDArray[np.float32] | None = None
    ) -> NDArray[np.float32]:
        """The action for one observation. Exploring, it is uniform in [-1, 1] for the first
        `learning_starts` steps (SB3; unless `warmup` is "policy"), then mu(s) plus noise,
        clipped to [-1, 1]; otherwise mu(s). `mu`, if given, is mu(obs) already computed
        (`DDPGBatch.act` computes all its agents' at once)."""
        c = self.config
        if explore and c.warmup == "uniform" and self.num_timesteps < c.learning_starts:
            return self.rng.uniform(-1.0, 1.0, self.act_dim).astype(np.float32)
        if mu is not None:
            action = mu
        elif self._kernels is not None:
            action = self._kernels.act({self.index: obs})[self.index]
        else:
            action = self.predict(obs)[0]
        if explore:
            action = np.clip(action + self.noise(), -1.0, 1.0)
        return action

    def predict(
        self, obs: ArrayLike, deterministic: bool = True
    ) -> tuple[NDArray[np.float32], None]:
        """(mu(obs), None) for one observation or a batch, like SB3's predict. The actor is
        deterministic either way (so is SB3's): exploration noise belongs to `act`."""
        return self.actor.on_array(obs), None

    # -- learning -----------------------------------------------------------------------------

    def store(
        self,
        obs: ArrayLike,
        action: ArrayLike,
        reward: float,
        next_obs: ArrayLike,
        terminated: bool,
        truncated: bool,
        mirror: Mirror | None = None,
    ) -> None:
        """Add a transition (next_obs: what `env.step` returned, also at an episode's end)
        and reset the exploration noise when the episode is over. With `mirror`, the
        transition's left-right mirror image goes in before it (the same step with the legs'
        roles exchanged, `rl.envs.mirror`; no environment step of its own)."""
        if mirror is not None:
            m = mirror
            self.buffer.add(m.obs(obs), m.action(action), reward, m.obs(next_obs), terminated)
        self.buffer.add(obs, action, reward, next_obs, terminated)
        self.num_timesteps += 1
        if terminated or truncated:
            self.noise.reset()

    def observe(
        self,
        obs: ArrayLike,
        action: ArrayLike,
        reward: float,
        next_obs: ArrayLike,
        terminated: bool,
        truncated: bool,
    ) -> dict[str, Tensor]:
        """`store`, then the gradient steps due: `gradient_steps` of them every `train_freq`
        steps from `learning_starts` on. Returns the last update's losses ({} if none)."""
        self.store(obs, action, reward, next_obs, terminated, truncated)
        losses: dict[str, Tensor] = {}
        if self.updates_due():
            for _ in range(self.config.gradient_steps):
                losses = self.update()
        return losses

    @property
    def mirror_weight(self) -> float:
        """The mirror loss's weight now: `mirror_loss` from `mirror_loss_start` steps on."""
        c = self.config
        return c.mirror_loss if self.num_timesteps >= c.mirror_loss_start else 0.0

    def updates_due(self) -> bool:
        """Whether gradient steps are due after the last `store`: from `learning_starts` on,
        every `train_freq` transitions."""
        c = self.config
        return self.num_timesteps >= c.learning_starts and self.num_timesteps % c.train_freq == 0

    @torch.no_grad()
    def td_target(self, rewards: Tensor, next_obs: Tensor, nonterminal: Tensor) -> Tensor:
        """r + gamma nonterminal Q'(s', mu'(s') [+ clipped noise]), with the smaller Q' of twin
        critics: (batch_size, 1) from (batch_size, .) tensors (with the kernels, in a buffer
        that the next call overwrites)."""
        if self._kernels is not None:
            k, i = self._kernels, self.index
            rows = k.batch[2:]  # rewards, next_obs, nonterminal of every agent
            for stacked, mine in zip(rows, (rewards, next_obs, nonterminal), strict=True):
                stacked[i].copy_(mine)
            return k.td_target(*rows, due=(i,))[i]
        c = self.config
        next_actions = self.actor_target(next_obs)
        if c.target_policy_noise > 0.0:
            noise = torch.empty_like(next_actions).normal_(
                0.0, c.target_policy_noise, generator=self.generator
            )
            clip = c.target_noise_clip
            next_actions = (next_actions + noise.clamp(-clip, clip)).clamp(-1.0, 1.0)
        next_q = torch.stack([q(next_obs, next_actions) for q in self.critic_target]).amin(0)
        return rewards + c.gamma * nonterminal * next_q

    def update(self) -> dict[str, Tensor]:
        """One gradient step on a minibatch: the critic on the mean squared TD error, then
        (every `policy_delay` steps) the actor up the critic's gradient, -mean Q(s, mu(s)), and
        the Polyak update of both targets. Returns 0-d loss tensors ("critic_loss", and
        "actor_loss" when the actor moved): `float()` them to log; not doing so costs nothing."""
        if self._kernels is not None:
            return self._kernels.update((self.index,))[0]
        check_mirror_maps(self.config, self.mirror)
        obs, actions, rewards, next_obs, nonterminal = self.buffer.sample(self.rng)
        target = self.td_target(rewards, next_obs, nonterminal)
        losses = {"critic_loss": self._critic_step(obs, actions, target)}
        self.n_updates += 1
        if self.n_updates % self.config.policy_delay == 0:
            if self.n_updates > self.config.actor_start:
                losses["actor_loss"] = self._actor_step(obs)
            self.soft_update()
        return losses

    @torch.no_grad()
    def soft_update(self) -> None:
        """The Polyak update of the targets, target <- (1 - tau) target + tau online."""
        torch._foreach_lerp_(self._targets, self._online, self.config.tau)

    def _critic_step(self, obs: Tensor, actions: Tensor, target: Tensor) -> Tensor:
        """An Adam step of the critics on their mean squared TD errors; returns the errors'
        sum."""
        loss = sum(F.mse_loss(q(obs, actions), target) for q in self.critic)
        self.critic_optimizer.zero_grad()
        loss.backward()
        self.critic_optimizer.step()
        return loss.detach()

    def set_prior(self, actor: Mapping[str, Tensor]) -> None:
        """Make the actor of state dict `actor` the prior `DDPGConfig.prior_loss` pulls
        towards (kept as a copy: frozen)."""
        self.prior = copy.deepcopy(self.actor).requires_grad_(False)
        self.prior.load_state_dict(actor)

    def _actor_step(self, obs: Tensor) -> Tensor:
        """An Adam step of the actor on -mean Q(s, mu(s)) of the (first) critic, plus the
        mirror-symmetry loss and the prior's pull; returns that loss."""
        actions = self.actor(obs)
        q = self.critic[0](obs, actions)
        loss = -q.mean()
        if self.prior is not None and self.config.prior_loss:
            weight = self.config.prior_loss * q.detach().abs().mean()
            loss = loss + weight * (actions - self.prior(obs)).square().sum(1).mean()
        if self.mirror is not None and self.mirror_weight:
            m = self.mirror
            images = self.actor(obs[:, m.obs_perm] * torch.from_numpy(m.obs_sign))
            mirrored = images[:, m.act_perm] * torch.from_numpy(m.act_sign)
            loss = loss + self.mirror_weight * (actions - mirrored).square().sum(1).mean()
        self.actor_optimizer.zero_grad()
        loss.backward()  # the critic's gradients too: its zero_grad clears them
        self.actor_optimizer.step()
        return loss.detach()

    def learn(
        self, total_timesteps: int, callback: Callback | None = None, progress_bar: bool = False
    ) -> Self:
        """Train for `total_timesteps` environment steps with `act` and `observe`, resetting
        the env as episodes end (the first reset seeded with `seed`); a later call continues
        the current episode. `callback(agent, info)` runs after every step (wrap the env in
        gymnasium's RecordEpisodeStatistics for returns in info["episode"]); returning False
        stops."""
        DDPGBatch([self]).learn(total_timesteps, callback, progress_bar)
        return self

    # -- checkpoints --------------------------------------------------------------------------

    _MODULES = ("actor", "critic", "actor_target", "critic_target")
    _OPTIMIZERS = ("actor_optimizer", "critic_optimizer")

    def state_dict(self, include_buffer: bool = True) -> dict[str, Any]:
        """A snapshot (copies, safe to keep while training goes on) of everything the next
        steps depend on: networks, targets, optimisers, noise, numpy and torch generator
        states, counters and, unless include_buffer is False, the replay buffer. The
        environment's own state is the caller's to keep."""
        state = {
            name: _copied(getattr(self, name).state_dict())
            for name in self._MODULES + self._OPTIMIZERS
        }
        state |= {
            "noise": self.noise.state_dict(),
            "rng": self.rng.bit_generator.state,
            "generator": self.generator.get_state(),
            "num_timesteps": self.num_timesteps,
            "n_updates": self.n_updates,
        }
        if self.prior is not None:
            state["prior"] = _copied(self.prior.state_dict())
        if include_buffer:
            state["buffer"] = self.buffer.state_dict()
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a `state_dict` taken from an agent of the same config and spaces; without a
        buffer in it, the buffer is emptied."""
        for name in self._MODULES + self._OPTIMIZERS:
            getattr(self, name).load_state_dict(state[name])
        self.noise.load_state_dict(state["noise"])
        self.rng.bit_generator.state = state["rng"]
        self.generator.set_state(state["generator"])
        self.num_timesteps, self.n_updates = state["num_timesteps"], state["n_updates"]
        if "prior" in state:
            self.set_prior(state["prior"])
        if "buffer" in state:
            self.buffer.load_state_dict(state["buffer"])
        else:
            self.buffer.pos = self.buffer.size = 0

    def save(self, path: str | Path, include_buffer: bool = False) -> None:
        """Write config, space sizes and `state_dict(include_buffer)` with torch.save (the
        buffer is left out by default: at 1e6 transitions it is large)."""
        self.save_state(path, self.state_dict(include_buffer))

    def save_state(self, path: str | Path, state: dict[str, Any]) -> None:
        """Write `state`, a `state_dict` this agent took earlier, as `save` would have then."""
        torch.save(
            {
                "config": asdict(self.config),
                "dims": (self.obs_dim, self.act_dim),
                "seed": self.seed,
                "state": state,
            },
            path,
        )

    @classmethod
    def load(cls, path: str | Path, env: gym.Env | None = None) -> DDPG:
        """A new agent from a `save` file, to learn on: on `env` if given (for `learn`), else
        on Box(-inf, inf) observations and Box(-1, 1) actions of the saved sizes. Sets torch's
        threads as its config says and allocates its replay buffer; to act, load a
        `rl.learning.policy.Policy` instead, which does neither."""
        saved = torch.load(path, weights_only=True)
        config = DDPGConfig(**saved["config"])
        obs_dim, act_dim = saved["dims"]
        spaces = (
            Box(-np.inf, np.inf, (obs_dim,), np.float32),
            Box(-1.0, 1.0, (act_dim,), np.float32),
        )
        agent = cls(spaces if env is None else env, config, saved["seed"])
        agent.load_state_dict(saved["state"])
        return agent


def _copied(state: Any) -> Any:
    """A deep copy in which each tensor is a compact clone: a slice of a batch's stacks would
    deep-copy (and save) its whole stack."""
    if isinstance(state, Tensor):
        return state.clone()
    if isinstance(state, Mapping):
        return {key: _copied(value) for key, value in state.items()}
    if isinstance(state, list | tuple):
        return type(state)(_copied(value) for value in state)
    return copy.deepcopy(state)


class DDPGBatch:
    """K `DDPG` agents trained together, each exactly as it would be alone but for float32
    rounding: each keeps its own seed, generators, replay buffer, noise and counters, while
    their networks are stacked and updated in one pass (`rl.learning.ddpg_kernels`), which on
    small networks costs little more than one agent's. The agents need one config and one pair
    of spaces; with config.kernels False they update one after the other. Building a batch
    moves the agents' parameters into its stacks: an agent belongs to the batch built last with
    it (a batch of one agent alone is that agent's own)."""

    def __init__(self, agents: Sequence[DDPG]) -> None:
        if not agents:
            raise ValueError("a batch needs at least one agent")
        self.agents = list(agents)
        kernels = self.agents[0]._kernels
        if kernels is not None and kernels.agents != self.agents:
            kernels = KernelSteps(self.agents)
        self._kernels = kernels

    def act(
        self, observations: Sequence[ArrayLike | None], explore: bool
    ) -> list[NDArray[np.float32] | None]:
        """`DDPG.act` of every agent on its observation, mu(s) computed for all at once; an
        agent whose observation is None is skipped (and draws no random numbers)."""
        given = {i: obs for i, obs in enumerate(observations) if obs is not None}
        mu = None if self._kernels is None else self._kernels.act(given)
        return [
            None if i not in given else agent.act(given[i], explore, None if mu is None else mu[i])
            for i, agent in enumerate(self.agents)
        ]

    def update(self, due: Sequence[int]) -> list[dict[str, Tensor]]:
        """`DDPG.update` of the agents at indices `due`; returns their losses."""
        if self._kernels is None:
            return [self.agents[i].update() for i in due]
        return self._kernels.update(due)

    def train(self, stored: Sequence[int]) -> None:
        """The gradient steps due after the agents at indices `stored` each stored a
        transition: with `store`, what `DDPG.observe` does for each."""
        due = [i for i in stored if self.agents[i].updates_due()]
        if due:
            for _ in range(self.agents[0].config.gradient_steps):
                self.update(due)

    def run(
        self,
        steppers: Sequence[Stepper | None],
        ticks: int,
        timings: Timings | None = None,
        tick: Callable[[], bool | None] | None = None,
    ) -> None:
        """The training loop, `ticks` times: mu(s) and exploration for every agent whose
        stepper is given (`act`), each stepper's `advance`, then the gradient steps due of the
        agents whose `advance` allowed them (`train`), then `tick()`, which stops the loop by
        returning False. `learn` runs it on the agents' own environments, the trainer
        (`rl.learning.trainer`) on its runs'; `timings`, if given, counts the acting and the
        updates as "update", the steppers' time as theirs."""
        update = nullcontext() if timings is None else timings.part("update")
        for _ in range(ticks):
            with update:
                actions = self.act([None if s is None else s.obs for s in steppers], explore=True)
            stored = [
                i
                for i, (stepper, action) in enumerate(zip(steppers, actions, strict=True))
                if stepper is not None and stepper.advance(action)
            ]
            with update:
                self.train(stored)
            if tick is not None and tick() is False:
                return

    def learn(
        self, total_timesteps: int, callback: Callback | None = None, progress_bar: bool = False
    ) -> Self:
        """`DDPG.learn` of every agent on its own env, `total_timesteps` steps each; stops as
        soon as the callback returns False for one of them."""
        agents = self.agents
        if any(agent.env is None for agent in agents):
            raise RuntimeError("learn needs an environment: construct DDPG with one")
        steppers = [_OwnEnv(agent) for agent in agents]
        with tqdm(total=total_timesteps * len(agents), disable=not progress_bar) as bar:

            def tick() -> bool:
                bar.update(len(agents))
                verdicts = [] if callback is None else [callback(s.agent, s.info) for s in steppers]
                return False not in verdicts

            self.run(steppers, total_timesteps, tick=tick)
        return self


class Stepper(Protocol):
    """One agent's side of `DDPGBatch.run`: the environment its actions go to."""

    obs: NDArray[np.float32]
    """The observation the agent acts on next."""

    def advance(self, action: NDArray[np.float32]) -> bool:
        """Execute `action`, store the transition with the agent (`DDPG.store`) and move
        `obs` on; returns whether the agent's gradient steps due may run now."""
        ...


class _OwnEnv:
    """`DDPG.learn`'s stepper: the agent's own environment, reset as its episodes end (the
    first reset seeded with the agent's seed; a later `learn` continues the episode)."""

    def __init__(self, agent: DDPG) -> None:
        self.agent = agent
        if agent._obs is None:
            agent._obs, _ = agent.env.reset(seed=agent.seed)
        self.info: dict[str, Any] = {}
        """The last step's info, for `learn`'s callback."""

    @property
    def obs(self) -> NDArray[np.float32]:
        return self.agent._obs

    def advance(self, action: NDArray[np.float32]) -> bool:
        agent, env, obs = self.agent, self.agent.env, self.agent._obs
        next_obs, reward, terminated, truncated, self.info = env.step(action)
        agent.store(obs, action, float(reward), next_obs, terminated, truncated)
        agent._obs = env.reset()[0] if terminated or truncated else next_obs
        return True
