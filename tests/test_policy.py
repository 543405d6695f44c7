"""The policy object for acting: it loads a learner's or its own file without a replay buffer
or a process-wide torch setting, and acts as the learner's `predict` does, bit for bit."""

import tracemalloc

import numpy as np
import pytest
import torch
from gymnasium.spaces import Box

from rl.learning.ddpg import DDPG, DDPGConfig
from rl.learning.policy import POLICY_FORMAT, Policy

OBS_DIM, ACT_DIM = 5, 2
SPACES = (
    Box(-np.inf, np.inf, (OBS_DIM,), np.float32),
    Box(-1.0, 1.0, (ACT_DIM,), np.float32),
)


@pytest.fixture
def learner_file(tmp_path):
    """A learner of the default 1M-transition buffer, trained a few steps, saved as the
    trainer saves its policies."""
    agent = DDPG(SPACES, DDPGConfig(hidden=(16, 16), batch_size=8, learning_starts=10), seed=0)
    rng = np.random.default_rng(1)
    for _ in range(30):
        obs, next_obs = rng.standard_normal((2, OBS_DIM))
        agent.observe(obs, agent.act(obs, explore=True), 1.0, next_obs, False, False)
    agent.save(tmp_path / "policy.pt")
    return agent, tmp_path / "policy.pt"


def peak_bytes(load, path) -> int:
    tracemalloc.start()
    load(path)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak


def test_a_policy_acts_as_its_learner_bit_for_bit(learner_file, tmp_path):
    agent, path = learner_file
    obs = np.random.default_rng(2).standard_normal((50, OBS_DIM)).astype(np.float32)
    policy = Policy.load(path)
    expected = agent.predict(obs)[0]
    assert np.abs(expected).max() > 1e-3  # trained actions, not the near-0 start's
    np.testing.assert_array_equal(policy.predict(obs)[0], expected)
    np.testing.assert_array_equal(policy.predict(obs[0])[0], agent.predict(obs[0])[0])
    policy.save(tmp_path / "actor.pt")
    shipped = Policy.load(tmp_path / "actor.pt")
    np.testing.assert_array_equal(shipped.predict(obs)[0], expected)
    assert torch.load(tmp_path / "actor.pt", weights_only=True)["policy_format"] == POLICY_FORMAT
    assert (shipped.obs_dim, shipped.hidden, shipped.act_dim) == (OBS_DIM, (16, 16), ACT_DIM)


def test_loading_a_policy_allocates_no_buffer_and_leaves_torch_alone(learner_file):
    _, path = learner_file
    threads = torch.get_num_threads()
    torch.set_num_threads(2)  # a learner would set 1 (DDPGConfig.torch_threads)
    try:
        policy = Policy.load(path)
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(threads)
    assert not hasattr(policy, "buffer")
    # the learner's buffer: 1M rows of obs, action, reward, next obs, nonterminal in float32
    buffer = 1_000_000 * (2 * OBS_DIM + ACT_DIM + 2) * 4
    assert peak_bytes(DDPG.load, path) > buffer
    assert peak_bytes(Policy.load, path) < 1_000_000


def test_a_file_that_is_no_policy_is_refused(tmp_path):
    torch.save({"policy_format": 99}, tmp_path / "other.pt")
    with pytest.raises(ValueError, match="policy format 99"):
        Policy.load(tmp_path / "other.pt")
