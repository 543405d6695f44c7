"""The virtual-gravity controller: its forces are the virtual field's, its actuation is Harnack
et al.'s, and it walks their 10-s benchmark as far as their bug-fixed controller did."""

import numpy as np
import pytest

from controllers.virtual_gravity import (
    ACTUATION,
    HARNACK_START,
    VirtualGravityController,
    walk_distance_10s,
)
from rl.learning.baselines import compass_baseline, normalised_action
from robots.compass import compass_params
from toolbox.compass import CompassWalker
from toolbox.hybrid import simulate

PHI = 0.07
STATES = [
    np.array(x) for x in ([0.0, 0.0, -0.4, 2.0], [0.3, -0.2, -1.1, 0.3], [-0.25, 0.4, 0.5, -1.0])
]


@pytest.fixture(scope="module")
def walker() -> CompassWalker:
    return CompassWalker("harnack")


@pytest.fixture(scope="module")
def baseline() -> dict:
    return compass_baseline(PHI)


def _virtual_potential(theta: np.ndarray, phi: float) -> float:
    """-g tan(phi) sum m_i x_i of the harnack walker, the stance foot at x = 0, from its geometry
    written out by hand (independent of the Pinocchio model)."""
    p = compass_params("harnack")
    hip = -p.leg_length * np.sin(theta[0])
    stance_mass = -p.a * np.sin(theta[0])
    swing_mass = hip + p.b * np.sin(theta[1])
    moment = p.hip_mass * hip + p.leg_mass * (stance_mass + swing_mass)
    return -p.g * np.tan(phi) * moment


@pytest.mark.parametrize("x", STATES)
def test_forces_are_minus_the_gradient_of_the_virtual_potential(walker, x):
    controller = VirtualGravityController(walker, PHI)
    h = 1e-6
    gradient = [
        (_virtual_potential(x[:2] + h * e, PHI) - _virtual_potential(x[:2] - h * e, PHI)) / (2 * h)
        for e in np.eye(2)
    ]
    np.testing.assert_allclose(controller.virtual_forces(x), -np.array(gradient), atol=1e-8)


@pytest.mark.parametrize("x", STATES)
def test_level_walker_in_the_virtual_field_is_the_walker_on_the_slope(walker, x):
    """Gravity plus the field is g / cos(phi) tilted by phi: the walker on a slope phi (descending
    towards +x), with angles from its tilted vertical, theta - phi."""
    controller = VirtualGravityController(walker, PHI)
    on_slope = CompassWalker(compass_params("harnack", g=walker.params.g / np.cos(PHI)), PHI)
    np.testing.assert_allclose(
        walker.gravity(x[:2]) - controller.virtual_forces(x),
        on_slope.gravity(x[:2] - PHI),
        atol=1e-12,
    )


def test_hip_torque_is_internal_and_ankle_torque_acts_against_the_ground(walker):
    """S is physical: u2 leaves the angular momentum about the stance foot alone, u1 changes it
    at -u1 about y (the legs hinge about -y)."""
    x = STATES[1]
    q, _ = walker.floating_state(x)
    per_rate = np.array(
        [
            walker.angular_momentum(q, walker.floating_state(np.r_[x[:2], e])[1], (0.0, 0.0))
            for e in np.eye(2)
        ]
    )

    def momentum_rate(u: np.ndarray) -> float:
        return per_rate @ (walker.dynamics(x, ACTUATION @ u)[2:] - walker.dynamics(x)[2:])

    assert momentum_rate(np.array([0.0, 1.0])) == pytest.approx(0.0, abs=1e-12)
    assert momentum_rate(np.array([1.0, 0.0])) == pytest.approx(-1.0, abs=1e-12)


def test_zero_virtual_slope_gives_no_torque(walker):
    controller = VirtualGravityController(walker, 0.0)
    for x in STATES:
        np.testing.assert_array_equal(controller.actuator_torques(x), 0.0)
        np.testing.assert_array_equal(controller(0.0, x), 0.0)


def test_torques_stay_in_range_and_are_clipped(walker):
    controller = VirtualGravityController(walker, PHI)
    trajectory = simulate(
        walker, np.array(HARNACK_START), duration=3.0, controller=controller, control_period=0.01
    )
    u = np.array([controller.actuator_torques(x) for x in trajectory.x])
    assert (u >= -2.0).all() and (u <= 0.0).all()
    tight = VirtualGravityController(walker, PHI, u_range=(-0.5, 0.0))
    x = STATES[0]  # unclipped u = (-1.03, -0.17)
    np.testing.assert_allclose(tight.actuator_torques(x), [-0.5, controller.actuator_torques(x)[1]])
    np.testing.assert_allclose(tight(0.0, x), ACTUATION @ tight.actuator_torques(x))


def test_bad_arguments_are_refused(walker):
    with pytest.raises(ValueError, match="virtual_slope"):
        VirtualGravityController(walker, float("nan"))
    with pytest.raises(ValueError, match="u_range"):
        VirtualGravityController(walker, PHI, u_range=(0.0, -2.0))


def test_normalised_action_inverts_the_environments_map():
    np.testing.assert_allclose(normalised_action(np.array([-2.0, 0.0]), (-2.0, 0.0)), [-1.0, 1.0])
    np.testing.assert_allclose(normalised_action(np.array([-1.5, -1.0]), (-2.0, 0.0)), [-0.5, 0.0])


def test_analytic_walk_matches_harnacks_bug_fixed_controller(baseline):
    """Measured: hip 7.833 m, stance foot 7.652 m (Harnack et al.'s bug-fixed re-run: 7.65 m),
    13 heel strikes. The integrator reproduces these to far below 1 mm; 5 mm is what a change of
    the virtual slope by 0.002 rad moves the hip by, so a wrong sign, factor or field fails. The
    last heel strike is 0.67 s before the end and the next 0.08 s after it, so the foot figure
    does not sit on a jump."""
    walk = baseline["analytic"]
    assert not walk["fell"] and walk["steps"] == 13
    assert walk["hip_distance"] == pytest.approx(7.833, abs=5e-3)
    assert walk["foot_distance"] == pytest.approx(7.652, abs=5e-3)
    assert 7.6 <= walk["foot_distance"] <= walk["hip_distance"] <= 8.3


def test_walk_distance_defaults_to_harnacks_benchmark(walker, baseline):
    walk = walk_distance_10s(VirtualGravityController(walker, PHI), duration=1.0)
    assert walk.duration == pytest.approx(1.0) and walk.steps == 1 and not walk.fell
    assert baseline["analytic"]["duration"] == pytest.approx(10.0)


def test_mujoco_walk_matches_the_analytic_one(baseline):
    """The MuJoCo compass (rolling sphere feet, contact heel strike at 0.01-s resolution) walks
    within 15 % of the analytic model; measured 7.655 m (foot) and 7.795 m (hip), 13 steps."""
    analytic, mujoco = baseline["analytic"], baseline["mujoco"]
    assert not mujoco["fell"] and not mujoco["unstable"]
    assert mujoco["duration"] == pytest.approx(10.0)
    assert abs(mujoco["steps"] - analytic["steps"]) <= 1
    for key in ("hip_distance", "foot_distance"):
        assert mujoco[key] == pytest.approx(analytic[key], rel=0.15)
