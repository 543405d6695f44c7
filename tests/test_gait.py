"""The gait work: evaluation from many starts, pushes, the gait band's verdict, the mirror maps,
the speed and step reward terms and the position action mode."""

import json
import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import guidewalk
import rl  # noqa: F401
from controllers.assistance import BodyState, Push
from rl.envs.gait_phase import GaitPhase
from rl.envs.reward_terms import RewardTerms
from rl.learning.evaluation import (
    MIN_SWING,
    Rollout,
    band_verdict,
    episode_return,
    evaluate_policy,
    gait_figures,
    selection_rank,
    summarise,
)
from rl.profiles import PROFILES, GaitBand
from toolbox.gait_metrics import Touchdown, interlimb_phase

TODDLER = PROFILES["infant-planar"].gait_band


def feet(touchdowns: list[Touchdown]) -> tuple[list[float], list[float]]:
    """Each foot's landing times of a walk whose feet land only at its heel strikes."""
    return tuple([t.time for t in touchdowns if t.leg == leg] for leg in (0, 1))


def walk(step: float, period: float, steps: int = 20, fell: bool = False) -> Rollout:
    """A rollout of `steps` alternating landings `step` m apart every `period` s, both feet
    down a third of the time, each swing's sole 3 cm up at its highest."""
    touchdowns = [Touchdown(k * period, k % 2, k * step) for k in range(1, steps + 1)]
    duration = 10.0 if not fell else steps * period
    return Rollout(
        distance=steps * step,
        duration=duration,
        fell=fell,
        touchdowns=touchdowns,
        landings=feet(touchdowns),
        double_support=0.33,
        swing_peaks=[0.03] * steps,
    )


def test_a_toddlers_walk_is_in_the_band():
    # 0.45 m/s in 0.18 m steps: 2.5 steps/s, 0.55 leg lengths
    result = summarise([walk(0.18, 0.4, 25)] * 20, mass=10.9, band=TODDLER, full_duration=10.0)
    assert result["cadence"] == pytest.approx(2.5)
    assert result["step_length_ratio"] == pytest.approx(0.18 / 0.329)
    assert result["froude"] == pytest.approx(0.45**2 / (9.81 * 0.329))
    assert result["success_rate"] == 1.0 and result["in_band"] and result["failed"] == []


def test_a_scurry_fails_by_name():
    # 1.5 m/s in 11 cm steps (7731747's infant): too fast and too many steps, though 11 cm
    # is a third of the leg, inside the band
    result = summarise([walk(0.11, 0.0733, 136)] * 5, mass=10.9, band=TODDLER)
    assert result["failed"] == ["speed", "cadence"]


def test_falls_count_against_the_success_rate():
    rollouts = [walk(0.18, 0.4, 25)] * 17 + [walk(0.18, 0.4, 5, fell=True)] * 3
    result = summarise(rollouts, mass=10.9, band=TODDLER, full_duration=10.0)
    assert result["success_rate"] == pytest.approx(0.85) and result["failed"] == ["success"]


def test_a_two_footed_hop_fails_the_phase_and_the_flight():
    # the infant-planar policy that passed every other criterion: its heel strikes alternate
    # legs at every hop, 0.18 m apart every 0.4 s as a walk's, but both feet land together and
    # are off the ground a third of the time
    hop = walk(0.18, 0.4, 25)
    times = [t.time for t in hop.touchdowns]
    hop.landings, hop.flight = (times, times), 0.33
    result = summarise([hop] * 20, mass=10.9, band=TODDLER, full_duration=10.0)
    assert result["symmetry_index_length"] == pytest.approx(0.0, abs=1e-12)
    assert result["interlimb_phase"] == 0.0
    assert result["failed"] == ["phase", "flight"]


def test_a_walk_without_double_support_or_with_kicks_is_no_toddlers_walk():
    # the planar policy of 831a03e: both feet down 5 % of the time, 9 % in flight
    bounce = walk(0.18, 0.4, 25)
    bounce.double_support, bounce.flight = 0.05, 0.09
    result = summarise([bounce] * 20, mass=10.9, band=TODDLER, full_duration=10.0)
    assert result["failed"] == ["flight", "double_support"]
    # a swing foot kicked up to 0.15 m, 0.46 leg lengths, at every step
    kick = walk(0.18, 0.4, 25)
    kick.swing_peaks = [0.15] * 25
    result = summarise([kick] * 20, mass=10.9, band=TODDLER, full_duration=10.0)
    assert result["swing_height"] == pytest.approx(0.15)
    assert result["swing_height_ratio"] == pytest.approx(0.15 / 0.329)
    assert result["failed"] == ["swing_height"]
    # 1.5 % of the time in flight is within the band, 2.5 % is not
    for flight, failed in ((0.015, []), (0.025, ["flight"])):
        hop = walk(0.18, 0.4, 25)
        hop.flight = flight
        assert summarise([hop] * 20, 10.9, TODDLER, 10.0)["failed"] == failed


def test_the_interlimb_phase_is_when_the_right_foot_lands_in_the_left_stride():
    left = [0.0, 1.0, 2.0, 3.0]
    assert interlimb_phase(left, [0.5, 1.5, 2.5]) == pytest.approx(0.5)
    assert interlimb_phase(left, [0.3, 1.3, 2.3]) == pytest.approx(0.3)
    assert interlimb_phase(left, [0.0, 1.0, 2.0]) == 0.0  # together
    assert math.isnan(interlimb_phase(left, [])) and math.isnan(interlimb_phase([0.0], [0.5]))


def test_a_limp_fails_the_symmetry_criterion():
    touchdowns, x = [], 0.0
    for k in range(1, 21):  # left lands 26 cm ahead, right 8 cm ahead
        x += 0.26 if k % 2 == 0 else 0.08
        touchdowns.append(Touchdown(0.4 * k, k % 2, x))
    limp = Rollout(
        distance=x,
        duration=10.0,
        touchdowns=touchdowns,
        landings=feet(touchdowns),
        double_support=0.33,
        swing_peaks=[0.03] * 20,
    )
    result = summarise([limp] * 20, mass=10.9, band=TODDLER, full_duration=10.0)
    assert result["symmetry_index_length"] == pytest.approx(2 * 0.18 / 0.34)
    assert result["failed"] == ["length_symmetry"]


def walk_3d(widths: tuple[float, float], drift: float = 0.05, upright: float = 1.0) -> Rollout:
    """A toddler's walk in 3D: the left foot lands widths[0] m left of the pelvis, the right
    one widths[1] m right of it."""
    touchdowns = [
        Touchdown(0.4 * k, k % 2, 0.18 * k, widths[0] if k % 2 == 0 else -widths[1], 0.0)
        for k in range(1, 26)
    ]
    return Rollout(
        distance=4.5,
        duration=10.0,
        touchdowns=touchdowns,
        landings=feet(touchdowns),
        heading_drift=drift,
        upright=upright,
        double_support=0.33,
        swing_peaks=[0.03] * 25,
    )


def test_a_straight_upright_3d_walk_is_in_the_3d_band():
    band = PROFILES["infant"].gait_band
    result = summarise([walk_3d((0.05, 0.05))] * 20, mass=10.9, band=band, full_duration=10.0)
    assert result["step_width"] == pytest.approx(0.1)
    assert result["symmetry_index_lateral"] == 0.0 and result["in_band"]


def test_a_3d_walk_that_turns_leans_and_splays_fails_by_name():
    band = PROFILES["infant"].gait_band
    # the right foot lands twice as far out as the left: SI 2 (0.08 - 0.04) / 0.12
    splayed = summarise([walk_3d((0.04, 0.08))] * 20, mass=10.9, band=band, full_duration=10.0)
    assert splayed["symmetry_index_lateral"] == pytest.approx(2 / 3)
    assert splayed["step_width"] == pytest.approx(0.12)
    assert splayed["failed"] == ["lateral_symmetry"]
    crooked = walk_3d((0.02, 0.02), drift=0.5, upright=0.6)
    result = summarise([crooked] * 20, mass=10.9, band=band, full_duration=10.0)
    assert result["failed"] == ["step_width", "heading_drift", "upright"]


def test_a_rollout_measures_heading_and_uprightness():
    env = gym.make("guidewalk/Infant-v0", reset_noise_scale=0.0)
    env.unwrapped.model.opt.gravity[:] = 0.0  # nothing moves: straight and upright throughout
    (still,) = evaluate_policy(env, lambda obs: np.zeros(12), 1)
    assert still.upright == 1.0 and still.heading_drift == pytest.approx(0.0, abs=1e-9)
    env.unwrapped.model.opt.gravity[:] = (0.0, 0.0, -9.81)
    (fall,) = evaluate_policy(env, lambda obs: np.zeros(12), 1)
    assert fall.fell and 0.0 < fall.upright < 1.0  # the limp infant topples


class ScriptedTouchdowns(gym.Wrapper):
    """Reports a touchdown on every step, after the swings given in turn (s)."""

    def __init__(self, env: gym.Env, swings: tuple[float, ...]) -> None:
        super().__init__(env)
        self.swings, self.k = swings, 0

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        info = {**info, "touchdown": True, "swing_time": self.swings[self.k % len(self.swings)]}
        self.k += 1
        return obs, reward, terminated, truncated, info


def test_a_scuff_is_not_a_heel_strike():
    env = gym.make("guidewalk/InfantPlanar-v0", reset_noise_scale=0.0, episode_duration=0.48)
    env.unwrapped.model.opt.gravity[:] = 0.0  # it stands through the 48 control steps
    scripted = ScriptedTouchdowns(env, (0.02, 0.0, 0.3, MIN_SWING))  # scuff, hand-back, steps
    (result,) = evaluate_policy(scripted, lambda obs: np.zeros(6), 1)
    assert not result.fell and len(result.touchdowns) == 48 // 2  # the steps, not the scuffs


def test_a_pinned_foot_swings_from_one_heel_strike_to_the_next():
    env = gym.make("guidewalk/Compass-v0").unwrapped
    env.reset(seed=0)
    gait, sensors = env.gait, env.gait.sensors(env.data)
    assert gait.update(sensors, touchdown=True) and gait.stance == 1
    for _ in range(3):
        assert not gait.update(sensors, touchdown=False)
    assert gait.update(sensors, touchdown=True) and gait.stance == 0
    assert gait.swing_updates == 4  # the four updates since the last strike


def test_a_rollout_accounts_for_its_return_term_by_term():
    weights = {"alive": 0.1, "fall": 10.0, "speed": 0.05}
    env = gym.make("guidewalk/Infant-v0", reset_noise_scale=0.0, rewards=weights)
    (fall,) = evaluate_policy(env, lambda obs: np.zeros(12), 1)  # the limp infant topples
    assert fall.fell and set(fall.reward_terms) == set(weights)
    assert sum(fall.reward_terms.values()) == pytest.approx(fall.episode_return, abs=1e-9)
    assert fall.reward_terms["fall"] == -10.0
    steps = round(fall.duration / env.unwrapped.dt)
    assert fall.reward_terms["alive"] == pytest.approx(0.1 * (steps - 1))  # not on the fall
    rates = gait_figures(fall, mass=10.9, leg_length=0.329)["reward_rates"]
    assert rates["fall"] == pytest.approx(-10.0 / fall.duration)


def test_a_trials_return_is_the_rollouts_own():
    # the curriculum's trials take episode_return for rollout's: the same episode, bit for bit
    env = gym.make("guidewalk/InfantPlanar-v0", reset_noise_scale=0.02)
    policy = lambda obs: np.tanh(obs[:6])  # noqa: E731 - some motion, the same from each start
    for seed in (3, 4):
        (full,) = evaluate_policy(env, policy, 1, seed=seed)
        assert episode_return(env, policy, seed) == full.episode_return != 0.0


def test_a_dropped_infant_lands_on_both_feet_at_once():
    env = gym.make("guidewalk/InfantPlanar-v0", reset_noise_scale=0.0, action_mode="position")
    env.unwrapped._stand_qpos[1] += 0.05  # root z: 5 cm above its standing height
    (drop,) = evaluate_policy(env, lambda obs: np.zeros(6), 1)
    (left,), (right,) = drop.landings  # once each, together, after about sqrt(2 h / g)
    assert left == right == pytest.approx(math.sqrt(2 * 0.05 / 9.81), abs=0.03)
    assert drop.flight == pytest.approx(left / drop.duration, abs=0.005)


def test_a_band_needs_a_leg_length():
    with pytest.raises(ValueError, match="leg length"):
        GaitBand(leg_length=0.0)
    with pytest.raises(ValueError, match="min_success"):
        GaitBand(leg_length=1.0, min_success=2.0)


def test_nan_figures_fail_their_criteria():
    standing = Rollout(distance=0.0, duration=10.0)
    verdict = band_verdict(summarise([standing], 10.9, TODDLER, 10.0), TODDLER)
    assert {"cadence", "step_length", "success"} <= set(verdict["failed"])


def test_the_best_policy_is_the_one_in_the_band_before_the_one_that_falls_least():
    def summary(success: float, failed: list[str], distance: float) -> dict:
        falls = round(20 * (1 - success))
        verdict = {"in_band": not failed, "failed": failed}
        return {
            "falls": falls,
            "episodes": 20,
            "success_rate": success,
            "distance_10s": distance,
            **verdict,
        }

    limp = summary(1.0, ["length_symmetry"], 6.0)  # every start, but limping
    walk = summary(0.9, [], 4.0)  # in the band, its success at the band's least
    scurry = summary(1.0, ["cadence", "step_length"], 7.0)
    ranked = sorted((limp, walk, scurry), key=selection_rank, reverse=True)
    assert ranked == [walk, limp, scurry]
    assert selection_rank(summary(0.0, ["success"], 0.0)) == (-math.inf,)
    no_band = {"falls": 1, "episodes": 5, "success_rate": 0.8, "distance_10s": 3.0}
    assert selection_rank(no_band) == (0.0, 0.8, 1.0, 0, 3.0)
    backward = {**summary(0.0, ["speed", "success"], -4.6), "falls": 0}  # never falls
    forward = {**summary(0.0, ["speed", "cadence", "step_length", "success"], 1.5), "falls": 15}
    assert max((backward, forward), key=selection_rank) is forward


def test_push_is_one_impulse_per_episode():
    push = Push(2.0, time=0.5, duration=0.01)
    state = BodyState(np.zeros(3), np.zeros(3), 0.0)
    forces = [push.wrench(BodyState(state.position, state.velocity, t))[0][0] for t in (0.0, 0.5)]
    assert forces == [0.0, 200.0] and push.wrench(state)[0][0] == 0.0
    push.reset()
    assert push.wrench(BodyState(state.position, state.velocity, 0.6))[0][0] == 200.0


def test_a_push_gives_the_robot_its_impulse():
    env = gym.make("guidewalk/InfantPlanar-v0", reset_noise_scale=0.0)
    base, mass = env.unwrapped, 10.90487
    speeds = []
    for push in (None, Push(2.0, time=0.0, duration=base.dt)):
        env.reset(seed=0)
        base.set_assistance(push)
        env.step(np.zeros(6))
        mujoco.mj_subtreeVel(base.model, base.data)
        speeds.append(base.data.subtree_linvel[1, 0])  # the centre of mass's
    assert speeds[1] - speeds[0] == pytest.approx(2.0 / mass, rel=0.1)  # less the feet's grip
    zero = lambda obs: np.zeros(6)  # noqa: E731
    evaluate_policy(env, zero, 2, seed=0, push=2.0)
    assert base.assistance is None
    with pytest.raises(ValueError, match="push"):
        evaluate_policy(env, zero, 1, push=-1.0)
    with pytest.raises(ValueError, match="episodes"):
        evaluate_policy(env, zero, 0)


@pytest.mark.parametrize("env_id", ["guidewalk/InfantPlanar-v0", "guidewalk/Infant-v0"])
def test_mirror_is_an_involution_that_fixes_a_symmetric_stance(env_id):
    env = gym.make(env_id, reset_noise_scale=0.0).unwrapped
    mirror = env.mirror()
    standing, _ = env.reset(seed=0)
    # the canonical symmetric state: only the stance flags tell it from its mirror image
    image = mirror.obs(standing)
    assert np.array_equal(image[:-2], standing[:-2]) and image[-2:].tolist() == [0.0, 1.0]
    noisy = np.random.default_rng(0).normal(size=standing.shape).astype(np.float32)
    assert np.array_equal(mirror.obs(mirror.obs(noisy)), noisy)
    action = np.arange(env.action_space.shape[0], dtype=np.float32)
    assert np.array_equal(mirror.action(mirror.action(action)), action)
    half = action.size // 2  # left leg first: the mirror swaps the legs' actions
    assert np.array_equal(mirror.action(action)[:half], action[half:])


def test_the_last_steps_jump_is_observed_and_is_its_own_mirror():
    env = gym.make("guidewalk/InfantPlanar-v0", observe_last_step=True).unwrapped
    plain = gym.make("guidewalk/InfantPlanar-v0").unwrapped
    obs, _ = env.reset(seed=0)
    assert obs.shape == (plain.observation_space.shape[0] + 1,) == env.observation_space.shape
    assert obs[-1] == 0.0  # no touchdown yet
    mirror = env.mirror()
    noisy = np.random.default_rng(0).normal(size=obs.shape).astype(np.float32)
    assert np.array_equal(mirror.obs(mirror.obs(noisy)), noisy)
    assert mirror.obs(noisy)[-1] == noisy[-1]
    actions = np.random.default_rng(1).uniform(-1.0, 1.0, (500, 6))
    for action in actions:
        obs, _, fell, truncated, info = env.step(action)
        if info["touchdown"] or fell or truncated:
            break
    assert info["touchdown"]
    # the landing foot's advance over the other foot, which stood still through the step
    stance = env.gait.stance
    jump = env.gait.foot_position(stance)[0] - env.gait.foot_position(1 - stance)[0]
    assert obs[-1] == pytest.approx(jump, abs=0.005) and obs[-1] != 0.0


def test_mirror_of_a_step_is_the_step_of_the_other_leg():
    env = gym.make("guidewalk/InfantPlanar-v0", reset_noise_scale=0.0).unwrapped
    mirror = env.mirror()
    env.reset(seed=0)
    action = np.array([0.5, -0.2, 0.1, -0.3, 0.0, 0.2], dtype=np.float32)
    for _ in range(5):
        after, *_ = env.step(action)
    env.reset(seed=0)
    for _ in range(5):
        mirrored, *_ = env.step(mirror.action(action))
    # the legs swapped; the gait phase reads the stance leg, which is the left in both
    joints = slice(2, 8)
    assert np.allclose(mirror.obs(after)[joints], mirrored[joints], atol=1e-5)


def test_speed_and_step_terms():
    terms = RewardTerms({"speed": 1.0, "step": 1.0}, target_step=0.2, target_speed=0.5)
    terms.reset((0.0, 0.0, 0.0, 0.0), 0.0)
    info = {"touchdown": False}
    at_target = terms((0, 0, 0, 0), 0.005, [0.0], 0.0, False, 0.0, False, info)
    assert at_target == pytest.approx(1.0)  # 0.5 m/s over 0.01 s, no touchdown
    steps = []
    # landing foot and its travel (m): first landings step the jump from the other foot, later
    # ones the smaller of the jump and half their own stride; each is paid at most the step
    # before it
    for leg, travel in ((1, 0.2), (0, 0.1), (1, 0.5), (0, 0.65), (1, 0.65)):
        info = {"touchdown": True, "stance": leg}
        terms((0, 0, 0, 0), 0.01, [0.0], 0.0, False, travel, False, info)
        steps.append(info["reward_step"])
    # 0.2 m; a step back; jump 0.4, stride 0.3 (0.15 m) after the step back; jump 0.15, stride
    # 0.55 (0.15 m: 3/4); stride 0.15 but no jump (a foot brought up beside the other)
    assert steps == pytest.approx([1.0, 0.0, 0.0, 0.5625, 0.0])
    info = {"touchdown": False}  # standing: no step, no speed
    assert terms((0, 0, 0, 0), 0.01, [0.0], 0.0, False, 0.5, False, info) == pytest.approx(0.0)
    with pytest.raises(ValueError, match="target_step"):
        RewardTerms(None, target_step=0.0)


def walk_paid(steps: tuple[float, float], cycles: int = 10, term: str = "step") -> list[float]:
    """The term (weight 1) paid at each landing of a walk whose feet alternate landing the
    given distances (m) ahead of the other foot."""
    terms = RewardTerms({term: 1.0}, target_step=0.18)
    terms.reset((0.0, 0.0, 0.0, 0.0), 0.0)
    paid, travel = [], 0.0
    for k in range(2 * cycles):
        travel += steps[k % 2]
        info = {"touchdown": True, "stance": k % 2}
        terms((0, 0, 0, 0), 0.0, [0.0], 0.0, False, travel, False, info)
        paid.append(info[f"reward_{term}"])
    return paid


def test_a_gallop_earns_nothing_of_the_step_term():
    # the left foot lands 18 cm ahead of the right, the right 15 cm behind it
    assert walk_paid((0.18, -0.15))[2:] == [0.0] * 18  # each lead step follows a step back


def test_a_step_to_limp_earns_nothing_of_the_step_term():
    # the left foot steps 18 cm ahead, the right only up beside it
    assert walk_paid((0.18, 0.0))[2:] == [0.0] * 18


def test_a_limp_earns_less_of_the_step_term_than_a_walk_over_the_same_ground():
    limp, walk = walk_paid((0.17, 0.12)), walk_paid((0.145, 0.145))
    assert limp[2:] == pytest.approx([(0.12 / 0.18) ** 2] * 18)  # the short step, twice
    assert walk[2:] == pytest.approx([(0.145 / 0.18) ** 2] * 18)


def test_the_symmetry_term_charges_a_limp_by_its_difference_of_steps():
    limp = walk_paid((0.17, 0.12), term="symmetry")
    assert limp == pytest.approx([0.0] + [-0.05 / 0.18] * 19)  # nothing to compare the first to
    assert walk_paid((0.145, 0.145), term="symmetry") == pytest.approx([0.0] * 20)
    assert walk_paid((0.18, -0.15), term="symmetry")[1:] == pytest.approx([-1.0] * 19)  # capped


def test_swing_term_charges_a_patter_and_pays_a_swing():
    terms = RewardTerms({"swing": 1.0}, target_swing=0.2)
    terms.reset((0.0, 0.0, 0.0, 0.0), 0.0)
    rewards = []
    for swing_time in (0.0, 0.01, 0.2, 0.3, 1.0):
        info = {"touchdown": True, "stance": 0, "swing_time": swing_time}
        terms((0, 0, 0, 0), 0.0, [0.0], 0.0, False, 0.0, False, info)
        rewards.append(info["reward_swing"])
    assert rewards == pytest.approx([-1.0, -0.95, 0.0, 0.5, 1.0])  # capped at 2 t*
    info = {"touchdown": False, "stance": 0, "swing_time": 0.0}
    assert terms((0, 0, 0, 0), 0.0, [0.0], 0.0, False, 0.0, False, info) == 0.0
    with pytest.raises(ValueError, match="target_swing"):
        RewardTerms(None, target_swing=-0.1)


def test_a_touchdown_counts_how_long_its_foot_swung():
    env = gym.make("guidewalk/InfantPlanar-v0", reset_noise_scale=0.0).unwrapped
    env.reset(seed=0)
    gait = GaitPhase(env.model)
    sensors = gait.sensors(env.data).copy()
    feet = gait._feet

    def feel(left: bool, right: bool) -> bool:
        sensors[feet[0]], sensors[feet[1]] = float(left), float(right)
        return gait.update(sensors)

    sensors[feet[0]] = sensors[feet[1]] = 1.0
    gait.reset(sensors, stance=0)
    assert [feel(True, False) for _ in range(7)] == [False] * 7  # the right foot swings
    assert feel(True, True) and gait.stance == 1 and gait.swing_updates == 7
    assert not feel(False, True) and feel(True, True)  # the left foot chatters: one update off
    assert gait.stance == 0 and gait.swing_updates == 1 and gait.airborne == [0, 0]
    for _ in range(3):  # a hop: both feet off the ground for 5 updates, and down together
        assert [feel(False, False) for _ in range(5)] == [False] * 5 and feel(True, True)
        assert gait.swing_updates == 0
    assert gait.stance == 1  # each hop swapped the legs
    assert [feel(False, True) for _ in range(2)] == [False] * 2  # the left foot swings
    assert [feel(False, False) for _ in range(4)] == [False] * 4  # a flight does not count
    assert feel(True, True) and gait.swing_updates == 2


def test_position_mode_holds_the_standing_posture_with_servos():
    env = gym.make("guidewalk/InfantPlanar-v0", action_mode="position", reset_noise_scale=0.0)
    model = env.unwrapped.model
    assert np.allclose(model.actuator_gainprm[:, 0], model.actuator_forcerange[:, 1] / 0.3)
    assert (model.actuator_biasprm[:, 2] < 0).all()  # damping from the joint's inertia
    env.reset(seed=0)
    for _ in range(50):
        obs, _, terminated, _, _ = env.step(np.zeros(6))
    assert not terminated and np.abs(obs[2:8]).max() < 0.1  # joints near the standing angles
    with pytest.raises(ValueError, match="action_mode"):
        gym.make("guidewalk/InfantPlanar-v0", action_mode="velocity")


def test_evaluate_command_reports_the_band(tmp_path, capsys):
    from rl.learning.config import TrainConfig
    from rl.learning.trainer import train

    train(TrainConfig(robot="infant-planar", steps=200, eval_every=100), tmp_path, progress=False)
    argv = ["evaluate", str(tmp_path), "--episodes", "3", "--push", "1", "--json"]
    assert guidewalk.main(argv) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["episodes"] == len(result["per_episode"]) == 3 and result["push"] == 1.0
    assert "success" in result["failed"] and not result["in_band"]
    assert guidewalk.main(["evaluate", str(tmp_path), "--episodes", "2"]) == 0
    assert "outside the gait band" in capsys.readouterr().out
    for bad in (["--episodes", "0"], ["--push", "-2"]):
        assert guidewalk.main(["evaluate", str(tmp_path), *bad]) == 2


def test_evaluate_shows_the_lateral_figures_in_3d():
    from rl.faces.commands.evaluate import render as render_evaluation

    band = PROFILES["infant"].gait_band
    result = summarise([walk_3d((0.05, 0.05))] * 3, mass=10.9, band=band, full_duration=10.0)
    result.update(run="RUN", policy="best_policy.pt", push=0.0, robot="infant")
    table = render_evaluation(result)
    assert "width m" in table and "yaw rad" in table and "in the gait band" in table
    result["robot"] = "infant-planar"
    assert "width m" not in render_evaluation(result)
