"""The stepping guide (Models gb+or and gi+or): the stepping controller's actions blended into the
learner's, or its closeness to them paid, the share withdrawn by the schedule; what the
environment executes, what the buffer stores, the run's files and its exact resume, batches,
refusals and the experiment's rows."""

import json
from dataclasses import replace

import numpy as np
import pytest
from test_trainer import rows, tiny

import guidewalk
from controllers.schedules import make_schedule
from rl.learning.baselines import SteppingPolicy
from rl.learning.config import GuideError, TrainConfig, make_env
from rl.learning.experiment import IMITATION, run_experiment
from rl.learning.guide import IMITATION_WIDTH, SteppingGuide, closeness, guide_share
from rl.learning.run_dir import RunDir
from rl.learning.trainer import Trainer, train, train_seeds

ZERO_POLICY_FALL = 123
"""Steps the infant-planar stands from seed 3's training start with zero actions: it falls."""
WALK = 500
"""Steps the stepping controller walks from that start: the whole 10-s episode."""


def guided(steps: int, **overrides):
    return tiny(steps, robot="infant-planar", parent="stepping", **overrides)


def stored_actions(trainer: Trainer) -> np.ndarray:
    """The transitions' actions in the order stored, each after its mirror image's."""
    buffer = trainer.agent.buffer
    return buffer.actions[1 : buffer.size : 2]


def walk(trainer: Trainer, steps: int) -> tuple[list[np.ndarray], int]:
    """The stepping controller's first `steps` actions from the run's first training start in
    an environment of its own, and how long that episode lasts."""
    c = trainer.config
    env = make_env(c)
    policy = SteppingPolicy(env)
    obs, _ = env.reset(seed=c.seed)
    actions, done = [], False
    while not done:
        actions.append(policy(obs))
        obs, _, terminated, truncated, _ = env.step(actions[-1])
        done = terminated or truncated
    return actions[:steps], len(actions)


def beside_unguided(
    config: TrainConfig, tmp_path, same: tuple[str, ...]
) -> tuple[Trainer, Trainer]:
    """The guided run of `config` and the same run without a parent in the same environment
    (an imitating run's observes the controller's clock), both trained, after checking that
    their replay buffers hold the same arrays `same`."""
    environment = config.environment_arguments()
    unguided = replace(config, parent="none", imitation=0.0, env_kwargs=environment)
    unguided = Trainer(unguided, tmp_path / "none")
    guide = Trainer(config, tmp_path / "guide")
    for trainer in (unguided, guide):
        trainer.run(progress=False)
    for name in same:
        np.testing.assert_array_equal(
            getattr(guide.agent.buffer, name), getattr(unguided.agent.buffer, name)
        )
    return guide, unguided


def test_at_a_share_of_one_the_robot_walks_the_controllers_walk(tmp_path):
    trainer = Trainer(guided(600, schedule="constant", eval_every=600), tmp_path)
    trainer.run(progress=False)
    assert trainer.guide.share == 1.0
    actions, length = walk(trainer, 600)
    assert length == WALK > 4 * ZERO_POLICY_FALL
    # the first episode is the controller's walk, whatever the learner's noisy actions were
    assert trainer.episodes == 1
    np.testing.assert_array_equal(stored_actions(trainer)[:WALK], np.array(actions))


def test_at_a_share_of_zero_the_actions_are_the_policys(tmp_path):
    config = guided(300, schedule="constant", x0=(0.0, 0.0))
    withdrawn, _ = beside_unguided(config, tmp_path, same=("obs", "actions", "rewards"))
    assert withdrawn.guide.share == 0.0
    action = np.full(withdrawn.env.action_space.shape, 0.3, np.float32)
    assert withdrawn.guide.guide(withdrawn.obs, action) == (action, 0.0)


def test_the_share_is_the_fraction_of_the_initial_help_left():
    x0 = np.array([0.0, 1.0])  # the 3D robots': no balance, all propulsion
    half = make_schedule("exponential", x0, half_life=100.0).update(100)
    assert guide_share(half, x0) == pytest.approx(0.5, rel=1e-12)
    assert guide_share(make_schedule("linear", 2 * x0, decay_steps=400).update(100), 2 * x0) == 0.75
    assert guide_share(np.zeros(2), np.zeros(2)) == 0.0


def test_a_blend_is_the_shares_mixture(tmp_path):
    env = make_env(guided(300))
    guide, alone = SteppingGuide(env, share=0.25), SteppingPolicy(make_env(guided(300)))
    obs, _ = env.reset(seed=3)
    alone.env.reset(seed=3)
    action = np.full(env.action_space.shape, -0.5, np.float32)
    expected = 0.75 * action + 0.25 * alone(obs)
    executed, bonus = guide.guide(obs, action)
    np.testing.assert_allclose(executed, expected, rtol=1e-6)
    assert bonus == 0.0
    with pytest.raises(ValueError, match="share must lie in"):
        guide.share = 1.5


def test_closeness_is_one_for_the_same_action_and_1_over_e_at_the_width():
    action = np.array([0.3, -0.2, 0.5, 0.0], np.float32)
    assert closeness(action, action) == 1.0
    apart = action + np.array([1.0, -1.0, 1.0, -1.0]) * IMITATION_WIDTH
    assert closeness(action, apart) == pytest.approx(np.exp(-1.0), rel=1e-6)
    assert closeness(action, action + 1.0) == pytest.approx(np.exp(-25.0), rel=1e-6)


def test_imitation_executes_the_policys_actions_and_pays_closeness_to_the_controllers(tmp_path):
    weight = 0.5
    # as many steps as come before the first update, so that the rewards steer no action: the
    # same states and actions as the unguided run's, since the controller moves no leg
    config = guided(200, schedule="constant", eval_every=200, imitation=weight)
    imitating, unguided = beside_unguided(config, tmp_path, same=("obs", "actions", "next_obs"))
    assert imitating.guide.share == 1.0
    size = imitating.agent.buffer.size
    bonus = (imitating.agent.buffer.rewards - unguided.agent.buffer.rewards)[:size, 0]
    assert size == 400 and bonus.max() > 1e-3
    assert (bonus >= 0.0).all() and (bonus <= weight + 1e-6).all()
    # each step's term, worked out again from the controller's action at its state
    env, actions = make_env(imitating.config), stored_actions(imitating)
    teacher = SteppingPolicy(env)
    obs, _ = env.reset(seed=imitating.config.seed)
    expected = []
    for action in actions:  # the training episodes again, each restarting from the next start
        expected.append(weight * closeness(action, teacher(obs)))
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            obs, _ = env.reset()
    np.testing.assert_allclose(bonus[1::2], expected, rtol=1e-4, atol=1e-7)


@pytest.mark.parametrize(
    ("overrides", "error", "message"),
    [
        ({"parent": "none", "imitation": 0.2}, GuideError, 'needs parent "stepping"'),
        ({"parent": "stepping", "imitation": -0.1}, ValueError, "at least 0"),
    ],
)
def test_an_imitation_term_without_the_guide_is_refused(overrides, error, message):
    with pytest.raises(error, match=message):
        TrainConfig(robot="infant-planar", **overrides)


def test_a_guided_run_logs_its_share_and_resumes_exactly(tmp_path):
    whole, halves = tmp_path / "whole", tmp_path / "halves"
    train(guided(1200, withdraw_steps=1200), whole, progress=False)
    train(guided(600, withdraw_steps=1200), halves, progress=False)
    trainer = Trainer.resume(halves, steps=1200)
    assert trainer.step == 600
    trainer.run(progress=False)
    curve = rows(whole / RunDir.PROGRESS)
    assert rows(halves / RunDir.PROGRESS) == curve
    config = json.loads((whole / RunDir.CONFIG).read_text())
    assert config["parent"] == "stepping" and config["schedule"] == "linear"
    assert config["refill"] == 0  # the guided transitions stay in the buffer
    shares = [float(row["guide_share"]) for row in curve]
    assert shares == pytest.approx([0.75, 0.5, 0.25, 0.0], rel=1e-12, abs=0.0)
    # the run's config.json trains again as it was, guided
    again = tmp_path / "again"
    argv = ["train", "--config", str(whole / RunDir.CONFIG), "--steps", "300", "--out", str(again)]
    assert guidewalk.main([*argv, "--no-progress"]) == 0
    assert json.loads((again / RunDir.CONFIG).read_text())["parent"] == "stepping"
    assert RunDir(again).read_progress()[0]["guide_share"] == curve[0]["guide_share"]


def test_the_curriculum_withdraws_the_guide_by_guided_trials(tmp_path):
    # 2-s episodes, so that the trials of a guided policy that walks end soon
    config = guided(
        600, schedule="curriculum", warmup_steps=300, env_kwargs={"episode_duration": 2.0}
    )
    trainer = Trainer(config, tmp_path)
    trainer.run(progress=False)
    shares = [float(row["guide_share"]) for row in RunDir(tmp_path).read_progress()]
    searches = [record for record in trainer.schedule.log if record.trials]
    assert searches and shares[-1] < 1.0 and shares == sorted(shares, reverse=True)


def test_each_seed_of_a_guided_batch_is_its_solo_run(tmp_path):
    config = guided(600, withdraw_steps=600)
    train_seeds(config, (0, 1), tmp_path / "batch", progress=False)
    train_seeds(config, (1,), tmp_path / "solo", progress=False)
    batch, solo = (RunDir.seed_folder(tmp_path / name, 1) for name in ("batch", "solo"))
    assert rows(batch / RunDir.PROGRESS) == rows(solo / RunDir.PROGRESS)
    assert rows(batch / RunDir.PROGRESS) != rows(
        RunDir.seed_folder(tmp_path / "batch", 0) / RunDir.PROGRESS
    )


@pytest.mark.parametrize(
    ("option", "message"),
    [
        (["--robot", "compass"], "compass has not"),
        (["--robot", "infant-planar", "--env", "action_mode=torque"], "action mode is 'torque'"),
    ],
)
def test_a_robot_the_controller_cannot_drive_is_refused_in_one_line(
    option, message, tmp_path, capsys
):
    out = tmp_path / "run"
    argv = ["train", *option, "--parent", "stepping", "--steps", "200", "--out", str(out)]
    code = guidewalk.main([*argv, "--no-progress"])
    out_text, err = capsys.readouterr()
    assert code == 2 and out_text == "" and err.count("\n") == 1 and message in err
    assert not out.exists()


def test_the_experiment_runs_the_guided_models(tmp_path):
    base = tiny(400, robot="infant-planar", eval_every=200, checkpoint_every=400, select_top=0)
    models = ("gb+or", "gi+or")
    summary = run_experiment(base, seeds=1, out=tmp_path, models=models, workers=1)
    assert set(summary["table"]) == set(models)
    for model, imitation in zip(models, (0.0, IMITATION), strict=True):
        config = json.loads((RunDir.seed_folder(tmp_path / model, 0) / RunDir.CONFIG).read_text())
        assert (config["parent"], config["imitation"]) == ("stepping", imitation)
        assert f"| {model} |" in (tmp_path / "table.md").read_text()
