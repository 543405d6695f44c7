"""Fine-tuning (`TrainConfig.init`, `guidewalk train --init`): a run starts from the given
policy's networks exactly, alone or as a batch of seeds, fills its buffer from that policy,
records the source, and refuses one that does not fit in one line."""

import hashlib
import json
from dataclasses import replace

import numpy as np
import pytest
import torch

import guidewalk
from rl.learning.config import TrainConfig
from rl.learning.ddpg import DDPGConfig
from rl.learning.fine_tuning import InitMismatchError
from rl.learning.policy import Policy, read_networks
from rl.learning.run_dir import RunDir
from rl.learning.trainer import Trainer, train, train_seeds


def tiny(**overrides) -> TrainConfig:
    learner = DDPGConfig(hidden=(32, 32), learning_starts=200, batch_size=64)
    fields = {"robot": "compass", "steps": 300, "eval_every": 300, "seed": 3, "ddpg": learner}
    return TrainConfig(**{**fields, **overrides})


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    """A run trained past its first updates, whose final policy the others start from."""
    out = tmp_path_factory.mktemp("source")
    train(tiny(), out, progress=False)
    return out


def same(module: torch.nn.Module, state: dict[str, torch.Tensor]) -> bool:
    mine = module.state_dict()
    return mine.keys() == state.keys() and all(torch.equal(mine[k], state[k]) for k in state)


def test_a_fine_tuned_run_starts_from_the_source_networks_exactly(source, tmp_path):
    networks = read_networks(source / RunDir.POLICY)
    trainer = Trainer(tiny(init=str(source), seed=5), tmp_path / "tuned")
    agent = trainer.agent
    for online, target, state in (
        (agent.actor, agent.actor_target, networks.actor),
        (agent.critic, agent.critic_target, networks.critic),
    ):
        assert same(online, state) and same(target, state)
    fresh = Trainer(tiny(seed=5), tmp_path / "fresh").agent
    assert not same(fresh.actor, networks.actor)  # what seed 5 alone starts from
    policy = source / RunDir.POLICY
    c = trainer.config
    assert c.init == str(policy.resolve()) and c.ddpg.warmup == "policy"
    assert c.init_sha256 == hashlib.sha256(policy.read_bytes()).hexdigest()


def test_each_seed_of_a_batch_starts_from_the_source_and_fills_its_buffer_with_it(source, tmp_path):
    # no update within the budget, no noise: the final policies are the start, and every
    # stored action is the source policy's
    learner = DDPGConfig(hidden=(32, 32), learning_starts=1000, gaussian_sigma=0.0)
    config = tiny(init=str(source / RunDir.POLICY), ddpg=learner, refill=0)
    train_seeds(config, [0, 1], tmp_path, progress=False)
    actor = read_networks(source / RunDir.POLICY).actor
    sha = hashlib.sha256((source / RunDir.POLICY).read_bytes()).hexdigest()
    for seed in (0, 1):
        run = RunDir.seed_folder(tmp_path, seed)
        final = read_networks(run / RunDir.POLICY).actor
        assert all(torch.equal(final[k], actor[k]) for k in actor)
        recorded = json.loads((run / RunDir.CONFIG).read_text())
        assert (recorded["init_sha256"], recorded["ddpg"]["warmup"]) == (sha, "policy")
        first = json.loads((run / RunDir.PROVENANCE).read_text())[0]
        assert first["init"] == {"source": recorded["init"], "sha256": sha}
    trainer = Trainer(replace(config, seed=0), tmp_path / "one")
    trainer.run(progress=False)
    buffer, start = trainer.agent.buffer, Policy.load(source / RunDir.POLICY)
    assert buffer.size == 300
    # equal to float32 rounding: acting runs the kernels' pass of one observation
    expected = start.predict(buffer.obs[:300])[0]
    np.testing.assert_allclose(buffer.actions[:300], expected, rtol=0, atol=1e-6)


def test_a_source_that_does_not_fit_is_refused_before_any_folder(source, tmp_path):
    cases = {
        "maps 4 observations through 32-32 to 2 actions, this run's 4 observations "
        "through 16-16": tiny(init=str(source), ddpg=DDPGConfig(hidden=(16, 16))),
        "critic does not fit": tiny(init=str(source), ddpg=DDPGConfig.td3(hidden=(32, 32))),
        "a policy of compass, this run trains infant-planar": tiny(
            init=str(source), robot="infant-planar"
        ),
    }
    for message, config in cases.items():
        with pytest.raises(InitMismatchError, match=message):
            Trainer(config, tmp_path / "refused")
        with pytest.raises(InitMismatchError, match=message):
            train_seeds(config, [0, 1], tmp_path / "refused", progress=False)
        assert not (tmp_path / "refused").exists()
    changed = tiny(init=str(source), init_sha256="0" * 64)
    with pytest.raises(InitMismatchError, match="has changed since"):
        Trainer(changed, tmp_path / "refused")
    with pytest.raises(FileNotFoundError, match="nor a shipped policy"):
        Trainer(tiny(init=str(tmp_path / "nowhere")), tmp_path / "refused")


def test_the_train_command_refuses_a_source_that_does_not_fit_in_one_line(source, tmp_path, capsys):
    out = tmp_path / "refused"
    argv = ["train", "--init", str(source), "--net", "16,16", "--steps", "300", "--out", str(out)]
    assert guidewalk.main([*argv, "--no-progress"]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and "actor maps 4 observations through 32-32" in error
    assert not out.exists()
