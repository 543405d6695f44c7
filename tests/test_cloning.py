"""The stepping controller cloned into an actor (Model g+or's warm start): the controller's clock
as an observation, DAgger, and a fine-tuned run that starts from the clone with its critic first.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import replace
from functools import partial

import gymnasium as gym
import numpy as np
import pytest
import torch

import rl  # noqa: F401  (registers the environments)
import rl.learning.trainer as trainer_module
from controllers.stepping import GAINS_FOLDER, StepPhase, load_gains
from rl.learning.baselines import SteppingPolicy, stepping_env
from rl.learning.cloning import CloneConfig, _Standardised, clone_stepping
from rl.learning.config import TrainConfig
from rl.learning.ddpg import DDPG, MLP, DDPGConfig
from rl.learning.run_dir import RunDir
from rl.learning.trainer import Trainer

TINY = CloneConfig(teacher_episodes=1, rounds=1, episodes=1, epochs=3, refit_epochs=2)


def test_step_phase_swings_after_double_support_and_lands_after_min_swing():
    phase = StepPhase(double_support=0.03, min_swing=0.05, stance=0)
    down, events = (True, True), []
    for _ in range(3):
        events.append(phase.advance(down, 0.01))
    assert events == [None, None, "lift"] and phase.state == "swing" and phase.time == 0.0
    # a touch of the swing foot before min_swing is a scuff, not a landing
    assert [phase.advance(down, 0.01) for _ in range(4)] == [None] * 4
    assert phase.stance == 0 and phase.advance(down, 0.01) == "land"
    assert (phase.stance, phase.state, phase.time) == (1, "double", 0.0)
    copy = StepPhase(0.03, 0.05)
    copy.load_state_dict(phase.state_dict())
    assert copy == phase


def test_the_environment_s_step_phase_is_the_controller_s_along_its_walk():
    env = stepping_env("infant")
    policy = SteppingPolicy(env)
    step_time = load_gains("infant").step_time
    obs, _ = env.reset(seed=3)
    swings = 0
    for _ in range(150):
        action = policy(obs)  # advances the controller's clock, as the environment's did
        phase = policy.controller.phase
        expected = [float(phase.swinging), min(phase.time / step_time, 2.0), 1 - 2 * phase.stance]
        np.testing.assert_allclose(obs[-3:], expected, rtol=0, atol=1e-6)
        swings += phase.swinging
        obs, _, terminated, _, _ = env.step(action)
        assert not terminated
    assert 60 < swings < 150  # it stepped: both phases were seen
    mirror = env.unwrapped.mirror()
    np.testing.assert_array_equal(mirror.obs(obs)[-3:], obs[-3:] * [1, 1, -1])


def test_the_step_phase_resumes_with_the_episode():
    env = stepping_env("infant")
    env.reset(seed=0)
    zero = env.unwrapped.position_action(np.zeros(env.action_space.shape[0]))
    for _ in range(9):
        env.step(zero)
    state = env.unwrapped.episode_state()
    after = [env.step(zero)[0] for _ in range(3)][-1]
    other = stepping_env("infant")
    other.reset(seed=5)
    other.unwrapped.restore_episode_state(state)
    resumed = [other.step(zero)[0] for _ in range(3)][-1]
    np.testing.assert_array_equal(resumed, after)


def test_an_environment_without_the_step_phase_observes_three_values_fewer():
    env = gym.make("guidewalk/Infant-v0", action_mode="position")
    phased = gym.make("guidewalk/Infant-v0", action_mode="position", observe_step_phase=True)
    assert phased.observation_space.shape[0] == env.observation_space.shape[0] + 3


def test_the_folded_actor_computes_the_standardised_one():
    rng = np.random.default_rng(0)
    obs = rng.normal(3.0, [0.1, 2.0, 50.0], (200, 3)).astype(np.float32)
    actor = _Standardised(obs, (8,), 2, torch.Generator().manual_seed(0))
    folded = MLP(3, (8,), 2, torch.Generator(), tanh=True)
    folded.load_state_dict(actor.folded())
    np.testing.assert_allclose(folded.on_array(obs), actor.act(obs), atol=1e-5)


def test_dagger_labels_the_teacher_s_walk_then_the_clone_s_states():
    env = stepping_env("infant")
    clone = clone_stepping(env, (16, 16), seed=0, config=TINY)
    first, second = clone.rounds
    # the controller walks the whole 10 s: 500 control steps of 0.02 s, every one labelled
    assert first == {**first, "labels": 500, "steps": 500, "falls": 0, "episodes": 1}
    assert second["labels"] == 500 + second["steps"] and 0.0 < second["mse"] < 0.1
    net = MLP(env.observation_space.shape[0], (16, 16), env.action_space.shape[0],
              torch.Generator(), tanh=True)  # fmt: skip
    net.load_state_dict(clone.actor)
    assert clone.record()["config"]["rounds"] == 1


@pytest.mark.parametrize("kernels", [True, False])
def test_the_actor_waits_actor_start_updates_while_the_critic_and_targets_move(kernels):
    env = gym.make("Pendulum-v1")
    env = gym.wrappers.RescaleAction(env, -1.0, 1.0)
    config = DDPGConfig(hidden=(8,), learning_starts=10, batch_size=8, actor_start=5,
                        kernels=kernels)  # fmt: skip
    agent = DDPG(env, config, seed=0)
    actor = [p.detach().clone() for p in agent.actor.parameters()]
    critic = [p.detach().clone() for p in agent.critic_target.parameters()]
    agent.learn(14)  # 5 updates (from step 10 on): the critic's, not yet the actor's
    assert agent.n_updates == 5
    assert all(torch.equal(a, p) for a, p in zip(actor, agent.actor.parameters(), strict=True))
    assert not all(
        torch.equal(c, p) for c, p in zip(critic, agent.critic_target.parameters(), strict=True)
    )
    agent.learn(1)
    assert not all(torch.equal(a, p) for a, p in zip(actor, agent.actor.parameters(), strict=True))


def test_a_run_that_follows_the_controller_observes_its_clock_where_the_profile_does_not():
    def clock(**fields) -> bool | None:
        return (
            TrainConfig(robot="infant-planar", **fields)
            .resolved()
            .env_kwargs.get("observe_step_phase")
        )

    assert clock() is None and clock(parent="none", init="infant-planar/p+or") is None
    assert clock(parent="none", init="stepping") is True
    assert clock(parent="stepping", imitation=0.2) is True and clock(parent="stepping") is None
    assert clock(parent="none", init="stepping", env_kwargs={"observe_step_phase": False}) is False


def test_a_fine_tuned_run_takes_the_profile_s_fine_tuning_learner_under_its_own_options():
    plain = TrainConfig(robot="infant").resolved().ddpg
    tuned = TrainConfig(robot="infant", parent="none", init="stepping").resolved().ddpg
    assert (plain.gaussian_sigma, plain.actor_start, plain.warmup) == (0.05, 0, "uniform")
    assert (tuned.gaussian_sigma, tuned.actor_start, tuned.prior_loss) == (0.01, 10_000, 4.0)
    assert tuned.warmup == "policy"
    own = replace(plain, gaussian_sigma=0.03)
    mine = TrainConfig(robot="infant", parent="none", init="stepping", ddpg=own).resolved()
    assert (mine.ddpg.gaussian_sigma, mine.ddpg.actor_start) == (0.03, 10_000)


def test_a_run_from_the_stepping_controller_starts_from_its_clone(tmp_path, monkeypatch):
    monkeypatch.setattr(trainer_module, "clone_stepping", partial(clone_stepping, config=TINY))
    config = TrainConfig(robot="infant", parent="none", init="stepping", steps=200,
                         eval_every=200, eval_episodes=1, select_top=0,
                         ddpg=DDPGConfig(hidden=(16, 16), learning_starts=100))  # fmt: skip
    trainer = Trainer(config, tmp_path / "run")
    reference = clone_stepping(stepping_env("infant"), (16, 16), seed=0, config=TINY)
    for name, value in trainer.agent.actor.state_dict().items():
        torch.testing.assert_close(value, reference.actor[name])
    gains = hashlib.sha256((GAINS_FOLDER / "infant.json").read_bytes()).hexdigest()
    assert trainer.config.init == "stepping" and trainer.config.init_sha256 == gains
    record = json.loads((tmp_path / "run" / RunDir.CLONE).read_text())
    assert [r["labels"] for r in record["rounds"]] == [r["labels"] for r in reference.rounds]
    changed = replace(trainer.config, init_sha256="0" * 64)
    with pytest.raises(Exception, match="stepping gains have changed"):
        Trainer(changed, tmp_path / "other")
    assert not (tmp_path / "other").exists()
