"""DDPGBatch: K learners on stacked networks, each as it would learn alone (to float32
rounding, measured here), learners that are not due left alone, compact checkpoints."""

from functools import partial

import numpy as np
import pytest
import torch
from gymnasium.spaces import Box

from rl.envs.mirror import Mirror
from rl.learning.ddpg import DDPG, DDPGBatch, DDPGConfig

OBS_DIM, ACT_DIM = 4, 2  # the compass's
SPACES = (
    Box(-np.inf, np.inf, (OBS_DIM,), np.float32),
    Box(-1.0, 1.0, (ACT_DIM,), np.float32),
)
OPTIONS = {"hidden": (64, 64), "batch_size": 64, "buffer_size": 500, "learning_starts": 10}
MIRROR = Mirror(  # the legs' angles and rates swapped
    np.array([1, 0, 3, 2]), np.ones(4, np.float32), np.array([1, 0]), np.ones(2, np.float32)
)


def filled(config: DDPGConfig, seed: int) -> DDPG:
    """An agent of `seed` with 300 random transitions of its own, every fifth one terminal."""
    agent = DDPG(SPACES, config, seed=seed, mirror=MIRROR)  # used with config.mirror_loss
    rng = np.random.default_rng(100 + seed)
    for i in range(300):
        agent.store(
            rng.standard_normal(OBS_DIM),
            rng.uniform(-1.0, 1.0, ACT_DIM),
            float(rng.standard_normal()),
            rng.standard_normal(OBS_DIM),
            terminated=i % 5 == 4,
            truncated=False,
        )
    return agent


def parameters(agent: DDPG) -> list[torch.Tensor]:
    modules = (agent.actor, agent.critic, agent.actor_target, agent.critic_target)
    return [p.detach().clone() for m in modules for p in m.parameters()]


def largest_difference(a: DDPG, b: DDPG) -> float:
    return max(
        (p - q).abs().max().item() for p, q in zip(parameters(a), parameters(b), strict=True)
    )


@pytest.mark.parametrize(
    "make",
    [DDPGConfig, DDPGConfig.td3, partial(DDPGConfig, mirror_loss=4.0)],
    ids=["ddpg", "td3", "mirror-loss"],
)
def test_each_learner_of_a_batch_follows_its_solo_run(make):
    """K = 4 seeds together against each alone, 1000 updates. Measured largest difference in
    any parameter, online or target, DDPG, TD3 and with the mirror loss: 0, bit for bit, on
    this project's machine (MKL on AVX-512); the bound, 1e-4, leaves room for other CPUs'
    kernels. Each learner draws the same random numbers as alone."""
    config = make(**OPTIONS)
    solo = [filled(config, seed) for seed in range(4)]
    for agent in solo:
        for _ in range(1000):
            agent.update()
    batch = DDPGBatch([filled(config, seed) for seed in range(4)])
    for _ in range(1000):
        losses = batch.update(range(4))
    assert len(losses) == 4 and set(losses[0]) == {"critic_loss", "actor_loss"}
    for together, alone in zip(batch.agents, solo, strict=True):
        assert together.n_updates == alone.n_updates == 1000
        assert largest_difference(together, alone) < 1e-4
        assert together.rng.bit_generator.state == alone.rng.bit_generator.state
        assert torch.equal(together.generator.get_state(), alone.generator.get_state())
        obs = np.ones(OBS_DIM)
        np.testing.assert_allclose(
            together.act(obs, explore=False), alone.act(obs, explore=False), atol=1e-5
        )


def test_a_batch_of_one_is_the_agent_itself():
    agent = filled(DDPGConfig(**OPTIONS), 0)
    alone = filled(DDPGConfig(**OPTIONS), 0)
    batch = DDPGBatch([agent])
    assert batch._kernels is agent._kernels  # not restacked
    for _ in range(20):
        batch.update([0])
        alone.update()
    assert all(map(torch.equal, parameters(agent), parameters(alone)))


def test_learners_that_are_not_due_stay_as_they_are():
    """Learner 1 sits out 10 updates (its optimisers' step counts then differ from the
    others', so the batch steps each learner on its own): it ends as a solo run of 20."""
    config = DDPGConfig.td3(**OPTIONS)
    batch = DDPGBatch([filled(config, seed) for seed in range(3)])
    before = parameters(batch.agents[1])
    for _ in range(10):
        batch.update([0, 2])
    assert all(map(torch.equal, parameters(batch.agents[1]), before))
    for _ in range(20):
        batch.update(range(3))
    for seed, updates in zip(range(3), (30, 20, 30), strict=True):
        alone = filled(config, seed)
        for _ in range(updates):
            alone.update()
        assert batch.agents[seed].n_updates == updates
        assert largest_difference(batch.agents[seed], alone) < 1e-5


def test_a_learners_checkpoint_holds_only_its_own_tensors(tmp_path):
    config = DDPGConfig(**OPTIONS)
    batch = DDPGBatch([filled(config, seed) for seed in range(3)])
    for _ in range(5):
        batch.update(range(3))
    state = batch.agents[2].state_dict(include_buffer=False)
    alone = DDPG(SPACES, config, seed=2).state_dict(include_buffer=False)
    assert state["actor"]["layers.0.weight"].untyped_storage().nbytes() == 64 * OBS_DIM * 4
    batch.agents[2].save(tmp_path / "agent.pt")
    restored = DDPG.load(tmp_path / "agent.pt")
    assert all(map(torch.equal, parameters(restored), parameters(batch.agents[2])))
    assert state.keys() == alone.keys()


def test_learners_of_a_batch_need_one_config():
    agents = [DDPG(SPACES, DDPGConfig(**OPTIONS)), DDPG(SPACES, DDPGConfig.td3(**OPTIONS))]
    with pytest.raises(ValueError, match="one config"):
        DDPGBatch(agents)
