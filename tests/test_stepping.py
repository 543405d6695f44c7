"""The stepping controller of the jointed bipeds: the joints it finds in each robot's model, its
left-right symmetry, its drive through the environment's action interface, and its tuned walks."""

import json

import numpy as np
import pytest

import guidewalk
import rl  # noqa: F401
from controllers.parent import body_properties
from controllers.stepping import (
    GAINS_FOLDER,
    LegJoints,
    SteppingController,
    SteppingGains,
    load_gains,
    save_gains,
)
from rl.envs.mirror import joint_mirror
from rl.learning.baselines import stepping_env, stepping_rollouts
from rl.learning.stepping_tuning import band_cost, searched
from rl.profiles import PROFILES
from robots.registry import get_robot
from toolbox.errors import GuidewalkError


@pytest.fixture(scope="module")
def envs():
    made = {robot: stepping_env(robot) for robot in ("infant-planar", "infant")}
    yield made
    for env in made.values():
        env.close()


def test_the_legs_joints_are_found_by_their_axes(envs, mimo_assets, monkeypatch):
    planar = LegJoints.from_model(envs["infant-planar"].unwrapped.model)
    assert not planar.three_d and planar.other == ()
    assert [sorted(leg) for leg in planar.legs] == [
        [("ankle", "pitch"), ("hip", "pitch"), ("knee", "pitch")]
    ] * 2
    infant = LegJoints.from_model(envs["infant"].unwrapped.model)
    assert infant.three_d and len(infant.legs[0]) == len(infant.legs[1]) == 6
    # the infant's lateral axes are signed per side, so that positive is outwards on either leg
    assert infant.legs[0]["hip", "roll"].sign == 1.0 and infant.legs[1]["hip", "roll"].sign == -1.0
    assert (
        infant.legs[0]["hip", "pitch"].actuator == 0
        and infant.legs[1]["knee", "pitch"].actuator == 9
    )
    monkeypatch.setenv("MIMO_ASSETS", str(mimo_assets))
    mimo_env = stepping_env("mimo")
    mimo = LegJoints.from_model(mimo_env.unwrapped.model)
    mimo_env.close()
    # MIMo's hip1 turns about +y (flexion negative), its right leg comes first; its foot
    # rotation (an ankle yaw) and its toes are held at zero
    assert mimo.legs[0]["hip", "pitch"].sign == -1.0 and mimo.legs[0]["hip", "pitch"].actuator == 8
    assert len(mimo.other) == 2 and ("ankle", "yaw") in mimo.legs[1] and mimo.three_d


@pytest.mark.parametrize("robot", ["infant-planar", "infant"])
def test_the_controller_is_left_right_symmetric(envs, robot):
    # the mirror image of a state, standing on the other leg, gets the mirror image of the targets
    env = envs[robot]
    base = env.unwrapped
    model, data = base.model, base.data
    qpos_perm, qpos_sign, qvel_perm, qvel_sign = joint_mirror(model)
    mirror = base.mirror()
    sites = get_robot(robot).foot_sites
    rng = np.random.default_rng(3)
    env.reset(seed=0)
    qpos = data.qpos.copy()
    qpos[base._root_nq :] += rng.uniform(-0.2, 0.2, model.nq - base._root_nq)
    qvel = rng.uniform(-0.5, 0.5, model.nv)
    gains = SteppingGains(double_support=0.05, stance_ankle=0.05, swing_foot=0.1)
    targets = []
    for stance, q, v, contacts in (
        (0, qpos, qvel, (True, False)),
        (1, qpos[qpos_perm] * qpos_sign, qvel[qvel_perm] * qvel_sign, (False, True)),
    ):
        base.set_state(q, v)
        controller = SteppingController(model, sites, gains, body_properties(robot).com_height)
        controller.reset(stance)
        steps = [controller.targets(data, contacts, 0.02) for _ in range(4)]  # double, swing
        assert controller.state == "swing"
        targets.append(steps[-1])
    left, right = targets
    dofs = model.jnt_dofadr[model.actuator_trnid[:, 0]]
    assert np.count_nonzero(left) >= len(left) - 2  # the stance ankle roll and yaw may be 0
    # to 1e-4 rad in 3D: MIMo's upper body, which the infant's carries over, has its centre of
    # mass 0.2 mm left of the midline (robots.infant.UPPER_BODY_INERTIAL)
    tolerance = 1e-4 if robot == "infant" else 1e-12
    np.testing.assert_allclose(right, left[mirror.act_perm] * qvel_sign[dofs], atol=tolerance)


@pytest.mark.parametrize("robot", ["infant-planar", "infant"])
def test_the_legs_inverse_kinematics_puts_the_ankle_where_asked(envs, robot):
    env = envs[robot]
    base = env.unwrapped
    model, data = base.model, base.data
    controller = SteppingController(
        model, get_robot(robot).foot_sites, SteppingGains(), body_properties(robot).com_height
    )
    lateral = 0.03 if robot == "infant" else 0.0
    for leg, shape in enumerate(controller.legs):
        joints = controller.joints.legs[leg]
        for reach in ([0.05, 0.0, -0.28], [0.08, lateral, -0.25], [-0.06, -lateral, -0.27]):
            pitch, roll, knee = shape.angles(np.array(reach))
            qpos = base._stand_qpos.copy()
            for key, angle in ((("hip", "pitch"), pitch), (("knee", "pitch"), knee)):
                qpos[joints[key].qpos] = joints[key].sign * angle
            if ("hip", "roll") in joints:
                qpos[joints["hip", "roll"].qpos] = joints["hip", "roll"].sign * roll
            base.set_state(qpos, np.zeros(model.nv))
            hip = data.xpos[1] + data.xmat[1].reshape(3, 3) @ shape.hip
            np.testing.assert_allclose(controller._ankle(data, leg) - hip, reach, atol=1e-9)


def test_position_action_gives_the_servos_their_targets(envs):
    env = envs["infant"]
    base = env.unwrapped
    env.reset(seed=0)
    # the actions reach the standing posture +- half of each joint's range, within the range
    low, high = base.model.actuator_ctrlrange.T
    stand = base._stand_qpos[base.model.jnt_qposadr[base.model.actuator_trnid[:, 0]]]
    targets = np.clip(stand + np.linspace(-0.9, 0.9, base.model.nu) * (high - low) / 2, low, high)
    env.step(base.position_action(targets))
    np.testing.assert_allclose(base.data.ctrl, targets, atol=1e-6)  # float32 actions
    with pytest.raises(ValueError, match="expected 12 targets"):
        base.position_action(targets[:3])


def test_gains_are_data_with_how_they_were_tuned(tmp_path):
    gains = SteppingGains().replace(c_d=0.7)
    path = save_gains(
        "infant", gains, {"command": "guidewalk tune-stepping --robot infant"}, tmp_path
    )
    assert json.loads(path.read_text())["command"].startswith("guidewalk tune-stepping")
    assert load_gains("infant", tmp_path) == gains
    with pytest.raises(GuidewalkError, match="no stepping gains for 'bolt'"):
        load_gains("bolt", tmp_path)
    with pytest.raises(ValueError, match="unknown stepping gains: knee"):
        gains.replace(knee=1.0)
    with pytest.raises(ValueError, match="finite"):
        SteppingGains(c_v=float("nan"))
    assert "lateral_c_d" not in searched("infant-planar") and "lateral_c_d" in searched("infant")


def test_the_band_cost_ranks_a_walk_in_the_band_first(envs):
    env = envs["infant-planar"]
    band = PROFILES["infant-planar"].gait_band
    tuned = stepping_rollouts(env, load_gains("infant-planar"), episodes=2)
    stumbling = stepping_rollouts(env, SteppingGains(step_time=0.4, clearance=0.0), episodes=2)
    assert stumbling["falls"] == 2 and tuned["falls"] == 0
    assert band_cost(tuned, band, 10.0) < band_cost(stumbling, band, 10.0) - 5.0


def test_tune_stepping_keeps_better_gains_with_its_command(tmp_path, capsys):
    args = ["tune-stepping", "--robot", "infant-planar", "--generations", "1", "--popsize", "2"]
    args += ["--episodes", "1", "--evaluate", "1", "--folder", str(tmp_path), "--json"]
    assert guidewalk.main(args) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["kept"] and result["search"]["evaluations"] == 3
    kept = json.loads((tmp_path / "infant-planar.json").read_text())
    command = "guidewalk tune-stepping --robot infant-planar --generations 1 --popsize 2 "
    command += f"--episodes 1 --sigma 0.15 --seed 0 --push 2 --evaluate 1 --folder {tmp_path}"
    assert kept["command"] == command and kept["gains"] == result["gains"]
    assert guidewalk.main([*args[:3], "--generations", "0", "--folder", str(tmp_path)]) == 2


def test_baseline_reports_the_stepping_walk_and_the_pushed_one(capsys):
    args = ["baseline", "infant-planar", "--episodes", "2", "--push", "2", "--json"]
    assert guidewalk.main(args) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["walk"]["episodes"] == result["pushed"]["episodes"] == 2
    assert result["push"] == 2.0 and "in_band" in result["walk"]
    assert guidewalk.main(["baseline", "infant-planar", "--episodes", "1", "--push", "0"]) == 0
    table = capsys.readouterr().out
    assert "stepping controller on infant-planar" in table and "swing/leg" in table


def test_action_noise_is_reproducible_and_a_learners_exploration_topples_the_3d_walk(envs):
    env = envs["infant"]
    calm = stepping_rollouts(env, episodes=2)
    noisy = [stepping_rollouts(env, episodes=2, action_noise=0.05) for _ in range(2)]
    distances = [[e["distance"] for e in walk["per_episode"]] for walk in noisy]
    assert distances[0] == distances[1]  # the noise is seeded by the starts' seed
    # the 3D profile's exploration noise, 0.05: the tuned walk falls from both starts
    assert calm["falls"] == 0 and noisy[0]["falls"] == 2
    assert noisy[0]["distance"] < calm["distance"] - 4.0


def test_tune_stepping_records_its_action_noise(tmp_path, capsys):
    args = ["tune-stepping", "--robot", "infant-planar", "--generations", "1", "--popsize", "2"]
    args += ["--episodes", "1", "--evaluate", "1", "--folder", str(tmp_path)]
    assert guidewalk.main([*args, "--action-noise", "0.02", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert "--push 2 --evaluate 1 --action-noise 0.02 --folder" in result["command"]
    assert guidewalk.main([*args, "--action-noise", "-1"]) == 2


@pytest.mark.parametrize("robot", sorted(p.stem for p in GAINS_FOLDER.glob("*.json")))
def test_the_tuned_controller_walks(robot, mimo_assets, monkeypatch):
    monkeypatch.setenv("MIMO_ASSETS", str(mimo_assets))
    env = stepping_env(robot)
    try:
        summary = stepping_rollouts(env, episodes=3)
    finally:
        env.close()
    record = json.loads((GAINS_FOLDER / f"{robot}.json").read_text())
    assert summary["falls"] == 0
    assert summary["distance"] == pytest.approx(record["distance_3_starts"], abs=0.05)
