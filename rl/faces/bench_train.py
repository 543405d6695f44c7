"""Training throughput of guidewalk's DDPG against Stable-Baselines3's, at identical settings.

Both learn on the same environment for the same number of steps with the same hidden layers,
batch 256, one gradient step per environment step from the first step on, Gaussian noise 0.1,
one torch thread and denormal floats flushed to zero (guidewalk's DDPG sets that by default;
both run under it, since it is process-wide, and SB3 gains from it too). At 400-300 the work is
mostly matrix products, so the FLOP rate the updates reach is also given as a share of the
machine's own matrix-product rate, measured in the same run at the same sizes. Where sbx-rl
(Stable-Baselines3 in JAX, jit-compiled: the `speed` extra) is installed, its DDPG is timed at
the same settings too, the fastest off-the-shelf learner on a CPU; without it the figures say so.

With seeds K > 1, a `DDPGBatch` of K learners (seeds 0..K-1, K environments stepped in turn)
is timed too: its aggregate learner steps per second (K environment steps per batch step), its
ratio to the single learner's, its FLOP share, and its memory: the process's peak resident set
(ru_maxrss) right after the batch's first rounds, before the single learner and SB3 exist, and
the bytes its replay buffers take when full (their preallocated arrays' nbytes; untouched pages
are not resident, so a short run's peak does not show them).
"""

from __future__ import annotations

import itertools
import os
import resource
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import torch

import rl  # noqa: F401  (registers the environments)
from rl.learning.ddpg import DDPG, DDPGBatch, DDPGConfig, ReplayBuffer

__all__ = ["benchmark_training", "matmul_flop_rate", "update_flops"]

BATCH = 256
SIGMA = 0.1


ROUNDS = 4
"""The timed steps are taken in this many alternating rounds of each implementation, so that a
drift of the machine's speed (clock, other load) over the minutes of the run falls on both."""


def benchmark_training(
    env_id: str, hidden: tuple[int, ...], steps: int = 3000, seeds: int = 1
) -> dict[str, Any]:
    """Steps per second of both implementations, their ratio, and the FLOP share; with
    `seeds` > 1, the same of a batch of that many learners and its memory."""
    if steps < 10 * ROUNDS:
        raise ValueError(f"steps must be at least {10 * ROUNDS}, got {steps}")
    if seeds < 1:
        raise ValueError(f"seeds must be at least 1, got {seeds}")
    torch.set_num_threads(1)
    torch.set_flush_denormal(True)
    learners: list[Callable[[int], object]] = []
    batch: dict[str, Any] = {}
    if seeds > 1:
        learn_batch, buffer_bytes = _ours_batch(env_id, hidden, seeds)
        learn_batch(steps // ROUNDS // 4)  # warm up, so that the peak below is the batch's
        batch = {"buffer_bytes": buffer_bytes, "peak_rss_mib": _peak_rss_mib()}
        learners.append(learn_batch)
    sbx = _sbx(env_id, hidden)
    learners += [_ours(env_id, hidden), _sb3(env_id, hidden), *([sbx] if sbx else [])]
    seconds = [0.0] * len(learners)
    for _ in range(ROUNDS):
        for i, learn in enumerate(learners):
            start = time.perf_counter()
            learn(steps // ROUNDS)
            seconds[i] += time.perf_counter() - start
    rates = [(steps // ROUNDS) * ROUNDS / t for t in seconds]
    sbx_rate = rates.pop() if sbx else None
    *batched, ours, sb3 = rates
    env = gym.make(env_id)
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    env.close()
    flops = update_flops(obs_dim, act_dim, hidden, BATCH)
    rate = matmul_flop_rate(hidden)
    if batched:
        aggregate = seeds * batched[0]
        batch = {
            "seeds": seeds,
            "steps_per_s": aggregate,
            "ratio_to_single": aggregate / ours,
            "flop_share": aggregate * flops / rate,
            **batch,
        }
    return {
        "env_id": env_id,
        "net": list(hidden),
        "steps": steps,
        "flush_denormal": True,
        "steps_per_s": ours,
        "sb3_steps_per_s": sb3,
        "ratio": ours / sb3,
        **(
            {"sbx_steps_per_s": sbx_rate, "ratio_to_sbx": ours / sbx_rate}
            if sbx_rate
            else {"sbx": "not installed (pip install sbx-rl, or the speed extra)"}
        ),
        "update_gflop": flops / 1e9,
        "matmul_gflops": rate / 1e9,
        "flop_share": ours * flops / rate,
        **({"batch": batch} if batch else {}),
    }


def _peak_rss_mib() -> float:
    """The process's peak resident set so far, in MiB (Linux gives ru_maxrss in KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _ours_batch(env_id: str, hidden: tuple[int, ...], seeds: int) -> tuple[Callable, int]:
    """A `DDPGBatch` of seeds 0..seeds-1 at `_ours`'s settings, past its first batch; returns
    its learn(steps) and its replay buffers' bytes when full."""
    agents = [DDPG(gym.make(env_id), _config(hidden), seed=seed) for seed in range(seeds)]
    batch = DDPGBatch(agents)
    batch.learn(BATCH)
    fields = ReplayBuffer.FIELDS
    buffer_bytes = sum(getattr(a.buffer, name).nbytes for a in agents for name in fields)
    return batch.learn, buffer_bytes


def _config(hidden: tuple[int, ...]) -> DDPGConfig:
    return DDPGConfig(
        hidden=hidden,
        batch_size=BATCH,
        learning_starts=BATCH,
        gaussian_sigma=SIGMA,
        torch_threads=1,
    )


def _ours(env_id: str, hidden: tuple[int, ...]) -> Callable[[int], object]:
    """guidewalk's DDPG, past its first batch; returns its learn(steps)."""
    agent = DDPG(gym.make(env_id), _config(hidden), seed=0)
    agent.learn(BATCH)  # fill one batch, as SB3's learning_starts below
    return agent.learn


def _sb3(env_id: str, hidden: tuple[int, ...]) -> Callable[[int], object]:
    """Stable-Baselines3's DDPG at the same settings, past its first batch; returns a
    learn(steps) that continues its run."""
    try:
        from stable_baselines3 import DDPG as SB3DDPG
    except ImportError:
        raise ValueError("the training benchmark needs stable-baselines3 (the dev extra)") from None
    return _sb3_api(SB3DDPG, env_id, hidden, warmup=BATCH)


def _sbx(env_id: str, hidden: tuple[int, ...]) -> Callable[[int], object] | None:
    """sbx's jit-compiled DDPG at the same settings, past its first batch and its compilation;
    None without sbx-rl. JAX is held to one thread, as torch is, if it is not running yet."""
    os.environ.setdefault(
        "XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
    )
    try:
        from sbx import DDPG as SBXDDPG
    except ImportError:
        return None
    return _sb3_api(SBXDDPG, env_id, hidden, warmup=2 * BATCH)  # the first updates compile


def _sb3_api(
    algorithm: type, env_id: str, hidden: tuple[int, ...], warmup: int
) -> Callable[[int], object]:
    """A DDPG of Stable-Baselines3's API (SB3's or sbx's) at guidewalk's settings, after
    `warmup` steps; returns a learn(steps) that continues its run."""
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.noise import NormalActionNoise

    env = gym.make(env_id)
    act_dim = env.action_space.shape[0]
    model = algorithm(
        "MlpPolicy",
        env,
        learning_starts=BATCH,
        batch_size=BATCH,
        train_freq=1,
        gradient_steps=1,
        action_noise=NormalActionNoise(np.zeros(act_dim), SIGMA * np.ones(act_dim)),
        policy_kwargs={"net_arch": list(hidden)},
        seed=0,
        device="cpu",
        verbose=0,
    )
    model.set_logger(Logger(folder=None, output_formats=[]))  # else each learn makes /tmp/SB3-*
    model.learn(warmup)
    return lambda steps: model.learn(steps, reset_num_timesteps=False)


def _layers(inputs: int, hidden: tuple[int, ...], outputs: int) -> list[tuple[int, int]]:
    sizes = [inputs, *hidden, outputs]
    return list(itertools.pairwise(sizes))


def update_flops(obs_dim: int, act_dim: int, hidden: tuple[int, ...], batch: int) -> float:
    """Matrix-product FLOPs of one DDPG update (2 per multiply-add): the target actor and
    critic forward, the critic forward and backward (inputs and weights: 3 forwards' worth),
    and the actor forward and backward with the critic forward and its input gradients."""
    actor = sum(2 * batch * a * b for a, b in _layers(obs_dim, hidden, act_dim))
    critic = sum(2 * batch * a * b for a, b in _layers(obs_dim + act_dim, hidden, 1))
    return float(actor + critic + 3 * critic + 3 * actor + 2 * critic)


def matmul_flop_rate(hidden: tuple[int, ...], repeats: int = 200) -> float:
    """FLOP/s of float32 matrix products at the network's sizes, on one thread."""
    shapes = _layers(hidden[0], hidden, hidden[-1])
    operands = [(torch.randn(BATCH, a), torch.randn(a, b)) for a, b in shapes]
    for x, w in operands:  # warm up
        x @ w
    start = time.perf_counter()
    for _ in range(repeats):
        for x, w in operands:
            x @ w
    elapsed = time.perf_counter() - start
    return repeats * sum(2 * BATCH * a * b for a, b in shapes) / elapsed
