"""The stepping guide (Model gb+or): the stepping controller's actions blended into the learner's,
the share withdrawn by the schedule; what the environment executes, what the buffer stores, the
run's files and its exact resume, batches, refusals and the experiment's row."""

import json

import numpy as np
import pytest
from test_trainer import rows, tiny

import guidewalk
from controllers.schedules import make_schedule
from rl.learning.baselines import SteppingPolicy
from rl.learning.config import make_env
from rl.learning.experiment import run_experiment
from rl.learning.guide import SteppingGuide, guide_share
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
    unguided = Trainer(tiny(300, robot="infant-planar", parent="none"), tmp_path / "none")
    withdrawn = Trainer(guided(300, schedule="constant", x0=(0.0, 0.0)), tmp_path / "guide")
    for trainer in (unguided, withdrawn):
        trainer.run(progress=False)
    assert withdrawn.guide.share == 0.0
    for name in ("obs", "actions", "rewards"):
        np.testing.assert_array_equal(
            getattr(withdrawn.agent.buffer, name), getattr(unguided.agent.buffer, name)
        )
    action = np.full(withdrawn.env.action_space.shape, 0.3, np.float32)
    assert withdrawn.guide.blend(withdrawn.obs, action) is action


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
    np.testing.assert_allclose(guide.blend(obs, action), expected, rtol=1e-6)
    with pytest.raises(ValueError, match="share must lie in"):
        guide.share = 1.5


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


def test_the_experiment_runs_the_guided_model(tmp_path):
    base = tiny(400, robot="infant-planar", eval_every=200, checkpoint_every=400, select_top=0)
    summary = run_experiment(base, seeds=1, out=tmp_path, models=("gb+or",), workers=1)
    assert set(summary["table"]) == {"gb+or"}
    run = RunDir.seed_folder(tmp_path / "gb+or", 0)
    assert json.loads((run / RunDir.CONFIG).read_text())["parent"] == "stepping"
    assert "| gb+or |" in (tmp_path / "table.md").read_text()
