"""The MuJoCo walking environments: gymnasium's API, bad input, rewards, assistance, endings."""

import math
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rl
from controllers.assistance import Assistance, ConstantWrench
from rl.envs.reward_terms import HARNACK_WEIGHTS, TERMS
from rl.learning.evaluation import evaluate_policy

ENV_IDS = list(rl.envs.ENV_IDS)
GOSWAMI_FIXED_POINT = (0.218775, -0.323775, -1.092867, -0.376135)
"""Post-impact state of the passive goswami gait on the 0.0525 rad slope (`guidewalk analyze
compass --params goswami --slope 0.0525`)."""
SUMMARY = ("distance", "mean_speed", "steps_taken", "cycle_adherence", "episode_time")


MIMO_ASSETS = Path(__file__).resolve().parents[1].parent / "shared" / "mimo"


@pytest.fixture(autouse=True)
def _mimo_assets(request, monkeypatch):
    """MIMo's environment reads its model from $MIMO_ASSETS; skip it where the assets are not."""
    callspec = getattr(request.node, "callspec", None)
    if callspec is not None and "MIMo" in str(callspec.params.get("env_id", "")):
        if not (MIMO_ASSETS / "mimo" / "MIMo_model.xml").exists():
            pytest.skip(f"MIMo assets not found at {MIMO_ASSETS}")
        monkeypatch.setenv("MIMO_ASSETS", str(MIMO_ASSETS))


def make(env_id, **kwargs):
    return gym.make(env_id, **kwargs).unwrapped


def passive_goswami(**kwargs):
    """The unactuated compass of the goswami preset, started on its passive limit cycle."""
    return make(
        "guidewalk/Compass-v0",
        params="goswami",
        slope=0.0525,
        torque_range=(0.0, 0.0),
        start_state=GOSWAMI_FIXED_POINT,
        **kwargs,
    )


def still(env):
    """An action that keeps the robot up for a while: no torque at all on the compass (+1 is
    u = 0 N m), a PD hold of the standing posture on the jointed robots."""
    if env.spec.id == "guidewalk/Compass-v0":
        return np.ones(env.action_space.shape, dtype=np.float32)
    q = env.data.qpos[env._root_nq :]
    dq = env.data.qvel[env._root_nv :]
    target = env._stand_qpos[env._root_nq :]
    return np.clip(5.0 * (target - q) - 0.2 * dq, -1.0, 1.0).astype(np.float32)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_check_env(env_id):
    env = make(env_id)
    check_env(env, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_observations_are_float32_and_actions_normalised(env_id):
    env = make(env_id)
    obs, info = env.reset(seed=1)
    assert obs.dtype == np.float32 and env.observation_space.dtype == np.float32
    assert env.observation_space.contains(obs)
    assert np.all(env.action_space.low == -1.0) and np.all(env.action_space.high == 1.0)
    for _ in range(5):
        obs, reward, _, _, info = env.step(env.action_space.sample())
        assert obs.dtype == np.float32 and np.isfinite(obs).all()
        assert isinstance(reward, float)
    for key in ("theta1", "theta2", "dtheta1", "dtheta2", "stance", "touchdown"):
        assert key in info
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_actions_raise(env_id, bad):
    env = make(env_id)
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    action[0] = bad
    with pytest.raises(ValueError, match="NaN or infinite"):
        env.step(action)
    with pytest.raises(ValueError, match="expected an action of"):
        env.step(np.zeros(env.action_space.shape[0] + 1))
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_out_of_range_actions_are_clipped(env_id):
    env = make(env_id)
    n = env.action_space.shape[0]
    signs = np.where(np.arange(n) % 2 == 0, 1.0, -1.0).astype(np.float32)
    outcomes = []
    for scale in (1.0, 7.5):
        env.reset(seed=3)
        for _ in range(10):
            obs, reward, *_ = env.step(scale * signs)
        outcomes.append((obs, reward))
    np.testing.assert_array_equal(outcomes[0][0], outcomes[1][0])
    assert outcomes[0][1] == outcomes[1][1]
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_forward_assistance_moves_the_hip_forward_faster(env_id):
    env = make(env_id)
    pushed = ConstantWrench(force=(5.0 * env.model.body_subtreemass[1], 0.0, 0.0))
    assert isinstance(pushed, Assistance)
    travel = {}
    for label, assistance in (("alone", None), ("pushed", pushed), ("removed", None)):
        env.set_assistance(assistance)
        env.reset(seed=0)
        start = env.body_state().position[0]
        for _ in range(20):
            *_, info = env.step(still(env))
        travel[label] = info["x_position"] - start
    assert travel["pushed"] > travel["alone"] + 0.05
    assert travel["removed"] == pytest.approx(travel["alone"])
    env.close()


def test_zero_strength_assistance_is_no_help():
    env = make("guidewalk/Compass-v0", assistance=ConstantWrench((50.0, 0.0, 0.0), strength=0.0))
    env.reset(seed=0)
    helped = [env.step(np.zeros(2, np.float32))[0] for _ in range(10)]
    env.set_assistance(None)
    env.reset(seed=0)
    alone = [env.step(np.zeros(2, np.float32))[0] for _ in range(10)]
    np.testing.assert_array_equal(helped, alone)
    with pytest.raises(TypeError, match="wrench"):
        env.set_assistance(object())


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_every_reward_term_is_in_info_and_sums_to_the_reward(env_id):
    weights = dict.fromkeys(TERMS, 0.5)
    env = make(env_id, rewards=weights)
    assert env.reward_weights == weights
    env.reset(seed=0)
    for _ in range(5):
        _, reward, _, _, info = env.step(env.action_space.sample())
        terms = [info[f"reward_{name}"] for name in TERMS]
        assert reward == pytest.approx(sum(terms))
        assert info["reward_or"] in (0.5, -0.5) and info["reward_for"] in (0.5, -0.5)
        assert info["reward_alive"] == 0.5 and info["reward_jerk"] <= 0.0
        assert info["reward_energy"] <= 0.0
    env.close()


@pytest.mark.parametrize(
    ("term", "flag", "holds", "pay"),
    [
        ("single", "single_support", lambda left, right: left != right, 0.5),
        ("flight", "flight", lambda left, right: not (left or right), -0.5),
    ],
)
def test_contact_terms_pay_exactly_the_steps_they_name(term, flag, holds, pay):
    env = make("guidewalk/InfantPlanar-v0", rewards={term: 0.5}, episode_duration=2.0)
    env.reset(seed=0)
    env.action_space.seed(0)
    paid, done = {True: set(), False: set()}, False
    while not done:
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        named = holds(*env.unwrapped.gait.contacts)
        assert info[flag] == named
        paid[named].add(reward)
        done = terminated or truncated
    assert paid == {True: {pay}, False: {0.0}}  # both kinds of step occurred, each paid right
    env.close()


def test_the_pinned_compass_is_never_in_flight():
    env = make("guidewalk/Compass-v0", rewards={"flight": 1.0})
    env.reset(seed=0)
    for _ in range(50):
        _, _, terminated, _, info = env.step(env.action_space.sample())
        assert info["flight"] is False and info["reward_flight"] == 0.0
        if terminated:
            break
    (episode,) = evaluate_policy(env, lambda obs: np.zeros(env.action_space.shape), 1)
    assert episode.flight == 0.0  # its feet have no contacts, and it is never in the air
    env.close()


def test_width_charges_the_feet_apart_beyond_the_target():
    targets = {"target_width": 0.05}
    env = make("guidewalk/Infant-v0", rewards={"width": 0.5}, reward_targets=targets)
    _, info = env.reset(seed=0)
    assert info["foot_width"] == pytest.approx(0.102, abs=0.002)  # hips 5.1 cm either side
    env.action_space.seed(0)
    paid = []
    for _ in range(10):
        _, reward, _, _, info = env.step(env.action_space.sample())
        excess = (info["foot_width"] - 0.05) / 0.05
        assert reward == pytest.approx(-0.5 * max(0.0, excess))
        paid.append(reward)
    # in proportion to the excess, beyond 2 d* too, and nothing once the feet come together
    assert min(paid) < -0.5 and any(-0.5 < r < 0.0 for r in paid) and 0.0 in paid
    toddler = make("guidewalk/Infant-v0", rewards={"width": 0.5})  # d* = 0.15 m
    toddler.reset(seed=0)
    assert toddler.step(still(toddler))[1] == 0.0


@pytest.mark.parametrize("yaw", [0.4, -0.4])
def test_heading_charges_the_turn_from_plus_x(yaw):
    env = make("guidewalk/Infant-v0", rewards={"heading": 0.5})
    env.reset(seed=0)
    base = env.unwrapped
    qpos, qvel = base.data.qpos.copy(), base.data.qvel.copy()
    qpos[3:7] = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]  # the pelvis turned about +z
    base.set_state(qpos, qvel)
    _, reward, _, _, info = env.step(still(env))
    assert info["heading"] == pytest.approx(yaw, abs=0.005)
    assert reward == pytest.approx(-0.5 * abs(info["heading"]))
    planar = make("guidewalk/InfantPlanar-v0", rewards={"heading": 0.5})
    planar.reset(seed=0)
    planar.action_space.seed(0)
    for _ in range(20):  # the plane has no heading to lose
        _, reward, terminated, _, _ = planar.step(planar.action_space.sample())
        assert reward == 0.0
        if terminated:
            break


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_progress_adds_up_to_the_final_distance(env_id):
    env = make(env_id, rewards={"distance": 1.0, "progress": 1.0}, episode_duration=2.0)
    env.reset(seed=0)
    env.action_space.seed(0)  # a run with a touchdown on every robot
    paid, touchdowns, done = [], 0, False
    while not done:
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        paid.append(info["reward_progress"])
        touchdowns += info["touchdown"]
        done = terminated or truncated
    assert sum(paid) == pytest.approx(info["reward_distance"], abs=1e-12)
    assert info["reward_distance"] == info["distance"] != 0.0
    assert touchdowns >= 1  # the jump to the new stance foot was paid too
    assert paid[:-1].count(0.0) < len(paid) - 1  # paid on the way, not only at the end
    env.close()


def test_compass_defaults_to_harnack_weights_and_rejects_unknown_terms():
    env = make("guidewalk/Compass-v0")
    assert env.reward_weights == HARNACK_WEIGHTS
    assert env.automaton == "harnack"
    env.close()
    assert make("guidewalk/Compass-v0", automaton="paper").automaton == "paper"
    with pytest.raises(ValueError, match="unknown reward term"):
        make("guidewalk/Compass-v0", rewards={"velocity": 1.0})
    with pytest.raises(ValueError, match="finite"):
        make("guidewalk/Compass-v0", rewards={"or": math.nan})


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_truncation_at_the_time_limit_reports_the_episode(env_id):
    env = make(env_id, episode_duration=0.2)
    env.reset(seed=0)
    for step in range(1, 21):
        _, _, terminated, truncated, info = env.step(still(env))
        if step < 20:
            assert not truncated and not terminated and "distance" not in info
    assert truncated and not terminated
    for key in SUMMARY:
        assert key in info
    assert info["episode_time"] == pytest.approx(0.2)
    assert 0.0 <= info["cycle_adherence"] <= 1.0
    assert info["mean_speed"] == pytest.approx(info["distance"] / 0.2)
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_unstable_simulation_truncates_with_a_flag(env_id):
    env = make(env_id, assistance=ConstantWrench(force=(1e30, 0.0, 1e30)))
    env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(still(env))
    assert truncated and not terminated and info["unstable"]
    assert np.isfinite(obs).all() and reward == 0.0
    for key in SUMMARY:
        assert key in info
    env.set_assistance(None)
    env.reset(seed=0)
    *_, info = env.step(still(env))
    assert not info["unstable"]
    env.close()


def test_compass_falls_and_is_penalised():
    env = make("guidewalk/Compass-v0", start_state=(0.3, -0.3, 2.0, 0.0))  # falling backwards
    env.reset(seed=0)
    for _ in range(300):
        _, _, terminated, truncated, info = env.step(np.ones(2, np.float32))
        if terminated or truncated:
            break
    assert terminated and not truncated
    assert info["reward_fall"] == -10.0
    assert info["distance"] == pytest.approx(0.0, abs=0.05)
    env.close()


def test_compass_angles_are_its_hinge_angles_and_rates():
    env = make("guidewalk/Compass-v0")
    obs, info = env.reset(seed=0)
    np.testing.assert_allclose(obs, (0.0, 0.0, -0.4, 2.0), atol=1e-6)
    for _ in range(15):
        obs, _, _, _, info = env.step(np.zeros(2, np.float32))
        assert info["stance"] == 0  # no heel strike yet
        np.testing.assert_allclose(obs, [*env.data.qpos[2:], *env.data.qvel[2:]], atol=1e-5)
        assert (info["theta1"], info["theta2"]) == pytest.approx(tuple(env.data.qpos[2:]))
    env.close()


def test_compass_swaps_legs_at_heel_strike():
    env = passive_goswami(rewards={"or": 1.0}, episode_duration=3.0)
    env.reset(seed=0)
    strikes = []
    for _ in range(300):
        obs, _, terminated, truncated, info = env.step(np.zeros(2, np.float32))
        if info["touchdown"]:
            strikes.append(info["stance"])
            assert obs[0] > 0.0 > obs[1]  # new stance leg ahead of the hip, swing leg behind
        if terminated or truncated:
            break
    assert strikes == [1, 0, 1, 0]
    assert truncated and info["steps_taken"] == 4
    assert info["cycle_adherence"] > 0.9


def test_cycle_adherence_is_that_of_the_episode_states():
    """The episode's adherence, counted step by step, against the toolbox's over its states:
    under the paper's automaton (no self-loops) the passive gait follows it on few steps."""
    from toolbox.rewards import cycle_adherence

    env = passive_goswami(automaton="paper", episode_duration=1.5)
    _, info = env.reset(seed=0)
    states = []
    truncated = False
    while not truncated:
        states.append([info[k] for k in ("theta1", "theta2", "dtheta1", "dtheta2")])
        *_, truncated, info = env.step(np.zeros(2, np.float32))
    states.append([info[k] for k in ("theta1", "theta2", "dtheta1", "dtheta2")])
    expected = cycle_adherence(states, "paper")
    assert 0.0 < expected < 0.2
    assert info["cycle_adherence"] == pytest.approx(expected, abs=1e-12)
    env.close()


@pytest.mark.parametrize("env_id", ["guidewalk/InfantPlanar-v0", "guidewalk/Bolt-v0"])
def test_physics_substeps_are_those_of_mj_step(env_id):
    """The step split at mj_step1/mj_step2 (rl.envs.walker) integrates bit for bit as
    mj_step(nstep=frame_skip) does, falls and contacts included, and leaves the gait phase's
    position and velocity sensors those of the new state."""
    env = make(env_id)
    env.reset(seed=0)
    model, data = env.model, env.data
    twin, probe = mujoco.MjData(model), mujoco.MjData(model)
    mujoco.mj_copyData(twin, model, data)
    rng = np.random.default_rng(1)
    contacts = 0
    for _ in range(100):
        env.step(rng.uniform(-1.0, 1.0, model.nu).astype(np.float32))
        twin.ctrl[:] = data.ctrl
        mujoco.mj_step(model, twin, nstep=env.frame_skip)
        assert np.array_equal(data.qpos, twin.qpos) and np.array_equal(data.qvel, twin.qvel)
        contacts += twin.ncon
        mujoco.mj_copyData(probe, model, twin)
        mujoco.mj_forward(model, probe)
        frames = env.gait.sensors(probe)[:24]  # foot and hip positions and velocities
        np.testing.assert_array_equal(env.gait.values[:24], frames)
    assert contacts > 100
    env.close()


@pytest.mark.parametrize("env_id", ["guidewalk/InfantPlanar-v0", "guidewalk/Infant-v0"])
def test_gait_phase_rates_are_the_derivatives_of_the_angles(env_id):
    """Rates against central differences of the angles along qvel, at random states."""
    env = make(env_id)
    model, data, gait = env.model, env.data, env.gait
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    base_qpos = data.qpos.copy()
    for _ in range(5):
        qpos = base_qpos.copy()
        qpos[env._root_nq :] += rng.uniform(-0.5, 0.5, model.nq - env._root_nq)
        qvel = rng.uniform(-2.0, 2.0, model.nv)
        angles = []
        for h in (-1e-6, 0.0, 1e-6):
            data.qpos[:] = qpos
            mujoco.mj_integratePos(model, data.qpos, qvel, h)
            data.qvel[:] = qvel
            mujoco.mj_step1(model, data)
            gait.update(gait.sensors(data))
            angles.append(np.array(gait.state))
        finite_difference = (angles[2][:2] - angles[0][:2]) / 2e-6
        np.testing.assert_allclose(angles[1][2:], finite_difference, rtol=1e-5, atol=1e-6)
    env.close()


def test_the_parent_system_holds_and_leads_the_limp_infant():
    """controllers' ParentSystem through the hook: without it the limp infant falls within a
    second; with it, it stays up and is led forward."""
    from controllers.parent import ParentSystem, body_properties, tune_parent

    body = body_properties("infant-planar")
    parent = ParentSystem(tune_parent("infant-planar"), body.standing_height, target_speed=0.3)
    outcomes = {}
    for label, assistance in (("alone", None), ("held", parent)):
        env = make("guidewalk/InfantPlanar-v0", assistance=assistance, episode_duration=2.0)
        env.reset(seed=0)
        for _ in range(200):
            *_, terminated, truncated, info = env.step(np.zeros(6, np.float32))
            if terminated or truncated:
                break
        outcomes[label] = (terminated, info["x_position"])
        env.close()
    assert outcomes["alone"][0]
    held_fell, held_x = outcomes["held"]
    assert not held_fell and held_x > 0.3


@pytest.mark.parametrize("env_id", ["guidewalk/Infant-v0", "guidewalk/MIMo-v0"])
@pytest.mark.parametrize(("saturation", "stands"), [(0.3, False), (0.1, True)])
def test_the_infants_servos_hold_it_standing_only_when_stiffer_than_gravity(
    env_id, saturation, stands
):
    # ankle flexion kp = 3.78 N m / saturation per side, against m g h of about 46 N m/rad:
    # 25 N m/rad in all at 0.3 rad lets the rigid body tip over, 76 at 0.1 rad holds it; MIMo's
    # own legs stand and tip alike (the 3D profiles' saturation_angle is 0.1)
    env = gym.make(env_id, action_mode="position", control_step=0.02, saturation_angle=saturation)
    for seed in range(3):
        env.reset(seed=seed)
        steps, terminated, truncated = 0, False, False
        while not (terminated or truncated):
            _, _, terminated, truncated, _ = env.step(np.zeros(env.action_space.shape))
            steps += 1
        assert terminated != stands
        assert steps == 500 if stands else steps < 200  # 10 s standing, or down within 4 s
