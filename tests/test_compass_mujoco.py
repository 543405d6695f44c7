"""The passive compass walker in MuJoCo walks the analytic limit cycle."""

import numpy as np
import pytest

from rl.envs.compass import HARNACK_START, CompassEnv
from rl.envs.compass_check import passive_mujoco_walk
from toolbox.compass import CompassWalker
from toolbox.hybrid import simulate_step
from toolbox.limit_cycle import find_limit_cycle

GOSWAMI_SLOPE = 0.0525


@pytest.fixture(scope="module")
def walker_and_cycle():
    walker = CompassWalker("goswami", GOSWAMI_SLOPE)
    return walker, find_limit_cycle(walker)


@pytest.mark.parametrize("pin_stance_foot", [True, False])
def test_passive_mujoco_compass_walks_the_analytic_cycle(walker_and_cycle, pin_stance_foot):
    walker, cycle = walker_and_cycle
    result = passive_mujoco_walk(walker, cycle, steps=20, pin_stance_foot=pin_stance_foot)
    assert result["steps"] >= 20
    assert not result["fell"]
    assert abs(result["period_rel_error"]) < 0.03
    assert result["mean_period"] == pytest.approx(cycle.period, rel=0.03)
    # Twenty steps of the analytic step length, downhill (the foot rolls a little unpinned).
    along_x = 20 * cycle.step_length * np.cos(GOSWAMI_SLOPE)
    assert result["distance"] == pytest.approx(along_x, rel=0.01 if pin_stance_foot else 0.06)


def test_pinned_compass_matches_the_analytic_period_closely(walker_and_cycle):
    result = passive_mujoco_walk(*walker_and_cycle, steps=20)
    assert abs(result["period_rel_error"]) < 0.002


def test_passive_mujoco_walk_rejects_no_steps(walker_and_cycle):
    with pytest.raises(ValueError, match="steps"):
        passive_mujoco_walk(*walker_and_cycle, steps=0)


@pytest.mark.parametrize("action", [(-0.5, 0.5), (0.6, 0.2), (0.0, 0.0)])
def test_actuated_mujoco_compass_follows_the_analytic_walker(action):
    """Harnack's actuation S u (u1 ankle, u2 hip) in MuJoCo against the toolbox's flow with the
    same torques, from Harnack's start state, over the first step."""
    walker = CompassWalker("harnack", 0.0)
    selection = np.array([[1.0, 1.0], [0.0, -1.0]])
    u = -1.0 + np.array(action)  # the action's [-1, 1] is [-2, 0] N m
    t, x, ended_by = simulate_step(
        walker,
        np.array(HARNACK_START),
        controller=lambda _t, _x: selection @ u,
        control_period=0.01,
        max_duration=2.0,
    )
    assert ended_by == "impact"
    env = CompassEnv("harnack", rewards={})
    env.reset(seed=0)
    for k in range(1, 200):
        obs, *_, info = env.step(np.array(action, dtype=np.float32))
        if info["touchdown"]:
            break
        analytic = [np.interp(0.01 * k, t, x[:, i]) for i in range(4)]
        np.testing.assert_allclose(obs, analytic, atol=0.02)
    assert env.data.time == pytest.approx(t[-1], abs=0.011)


def _virtual_gravity_episode(env: CompassEnv) -> list[dict]:
    """The infos of Asano's virtual-gravity walker (controllers) over one episode of `env`."""
    from controllers.virtual_gravity import VirtualGravityController

    controller = VirtualGravityController(CompassWalker("harnack"))
    obs, _ = env.reset(seed=0)
    infos = []
    for _ in range(1000):
        u = controller.actuator_torques(obs.astype(float))
        obs, _, terminated, truncated, info = env.step((u + 1.0).astype(np.float32))
        infos.append(info)
        if terminated or truncated:
            break
    assert truncated and not terminated
    return infos


def test_virtual_gravity_walks_as_far_in_mujoco_as_in_the_analytic_model():
    """Asano's virtual gravity over Harnack's 10-s episode: the analytic hybrid model gets
    7.65 m in 13 steps (`walk_distance_10s`, REFERENCES: 7.65 m)."""
    info = _virtual_gravity_episode(CompassEnv("harnack"))[-1]
    assert info["steps_taken"] == 13
    assert info["distance"] == pytest.approx(7.65, abs=0.05)
    assert info["cycle_adherence"] > 0.9


def test_the_speed_and_step_terms_pay_the_passive_gait_by_default():
    """The virtual-gravity gait is the passive one on the level: its 13 steps are paid almost in
    full against the default 0.59-m target, half against 0.8 m; its hip, which vaults, keeps a
    mean speed term of 0.68 against the passive gait's 0.79 m/s."""
    for targets, paid in ((None, 12.74), ({"target_step": 0.8}, 6.92)):
        env = CompassEnv("harnack", rewards={"speed": 1.0, "step": 1.0}, reward_targets=targets)
        infos = _virtual_gravity_episode(env)
        steps = [i["reward_step"] for i in infos if i["touchdown"]]
        assert len(steps) == 13 and sum(steps) == pytest.approx(paid, abs=0.01)
        assert np.mean([i["reward_speed"] for i in infos]) == pytest.approx(0.675, abs=0.005)
