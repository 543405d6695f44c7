"""The parent system: CasADi gain tuning, python-control analysis and the PD wrench."""

import json
import math

import numpy as np
import pytest

import guidewalk
from controllers.assistance import Assistance, BodyState
from controllers.loop_analysis import analyze_loop
from controllers.parent import ParentSystem, body_properties, parent_axes, tune_parent
from controllers.pd_tuning import InfeasibleSpecification, LoopSpec, tune_axis

MASS, WEIGHT = 10.0, 98.1


def test_critically_damped_pd_loop_overshoots_by_e_to_the_minus_two():
    """With zeta = 1 the PD zero makes y = 1 - exp(-wt) + wt exp(-wt): overshoot 100 e^-2 %."""
    axis = tune_axis("height", "position", MASS, WEIGHT, LoopSpec(settling_time=1.0))
    # step_info samples the response, so its peak lies a little below the analytic one
    assert axis.achieved["overshoot"] == pytest.approx(100 * math.exp(-2), abs=0.01)
    assert axis.achieved["damping_ratio"] == pytest.approx(1.0, abs=1e-6)
    assert axis.kd == pytest.approx(2 * math.sqrt(axis.kp * MASS), rel=1e-6)


def test_a_tuning_asked_again_is_not_solved_again():
    spec = LoopSpec(settling_time=0.7)
    first = tune_axis("height", "position", MASS, WEIGHT, spec)
    solves = tune_axis.cache_info().misses
    assert tune_axis("height", "position", MASS, WEIGHT, spec) is first
    assert tune_axis.cache_info().misses == solves
    heavier = tune_axis("height", "position", 2 * MASS, 2 * WEIGHT, spec)
    assert heavier.kp == pytest.approx(2 * first.kp, rel=1e-6)  # kp/m sets the poles
    first.summary()["achieved"].clear()  # a caller's copy; the cached tuning keeps its figures
    assert first.achieved


@pytest.mark.parametrize("zeta", [0.5, 0.7, 1.0, 1.5])
@pytest.mark.parametrize("settling", [0.3, 1.0])
def test_tuned_position_loop_meets_its_specification(zeta, settling):
    spec = LoopSpec(settling_time=settling, damping_ratio=zeta, max_force_fraction=50.0)
    axis = tune_axis("lateral", "position", MASS, WEIGHT, spec)
    assert axis.achieved["settling_time"] <= settling * 1.001
    assert axis.achieved["settling_time"] >= settling * 0.98  # the softest gains: no faster
    assert axis.kd == pytest.approx(2 * zeta * math.sqrt(axis.kp * MASS), rel=1e-6)
    assert axis.achieved["damping_ratio"] == pytest.approx(min(zeta, 1.0), abs=1e-6)
    assert axis.achieved["max_force_fraction"] <= 50.0


def test_sag_limit_sets_the_stiffness():
    spec = LoopSpec(settling_time=5.0, max_sag=0.01, sag_load=0.5, max_force_fraction=10.0)
    axis = tune_axis("height", "position", MASS, WEIGHT, spec)
    assert axis.kp == pytest.approx(0.5 * WEIGHT / 0.01, rel=1e-4)
    assert axis.achieved["settling_time"] < 5.0


def test_velocity_loop_is_first_order():
    spec = LoopSpec(settling_time=2.0, reference_error=0.5, max_force_fraction=1.0)
    axis = tune_axis("forward", "velocity", MASS, WEIGHT, spec)
    # 2 % settling of a first-order loop: ln(50) time constants, tau = (m + kd) / kp.
    # (step_info reads the settling time off a sampled response, hence 2 %)
    assert (MASS + axis.kd) / axis.kp == pytest.approx(2.0 / math.log(50), rel=2e-2)
    assert axis.achieved["overshoot"] == pytest.approx(0.0, abs=1e-6)
    analysis = analyze_loop(axis)
    assert analysis["stable"] and len(analysis["poles"]) == 1


@pytest.mark.parametrize(
    ("spec", "binding"),
    [
        (LoopSpec(settling_time=0.05, max_force_fraction=0.2), ["settling time", "force limit"]),
        (
            LoopSpec(settling_time=0.3, damping_ratio=1.5, max_force_fraction=5.0),
            ["settling time", "force limit"],
        ),
        (LoopSpec(max_sag=0.001, max_force_fraction=0.2), ["force limit", "sag limit"]),
    ],
)
def test_infeasible_specification_names_what_binds(spec, binding):
    with pytest.raises(InfeasibleSpecification) as error:
        tune_axis("height", "position", MASS, WEIGHT, spec)
    assert all(name in str(error.value) for name in binding)


def test_bad_specification():
    with pytest.raises(ValueError, match="damping_ratio"):
        LoopSpec(damping_ratio=0.0)
    with pytest.raises(ValueError, match="max_sag"):
        LoopSpec(max_sag=-1.0)


def test_axes_and_body_follow_the_robot():
    assert parent_axes("compass") == ("height", "forward")
    assert parent_axes("infant-planar") == ("height", "pitch", "forward")
    assert parent_axes("infant") == ("height", "lateral", "roll", "pitch", "yaw", "forward")
    body = body_properties("compass")
    assert body.mass == pytest.approx(20.0) and body.com_height == pytest.approx(0.75)
    assert body_properties("infant-planar").mass == pytest.approx(10.90487, abs=1e-5)


@pytest.fixture(scope="module")
def infant_parent():
    body = body_properties("infant")
    return ParentSystem(tune_parent("infant"), body.standing_height, target_speed=0.5), body


def state(position=(0.0, 0.0, 0.329), velocity=(0.0, 0.0, 0.0), rotation=None, omega=None, t=0.0):
    return BodyState(
        np.array(position, dtype=float),
        np.array(velocity, dtype=float),
        t,
        np.eye(3) if rotation is None else rotation,
        np.zeros(3) if omega is None else np.array(omega, dtype=float),
    )


def test_parent_is_an_assistance(infant_parent):
    assert isinstance(infant_parent[0], Assistance)


def test_balance_pushes_back_towards_standing(infant_parent):
    parent, body = infant_parent
    parent.strength = (1.0, 0.0)
    force, torque = parent.wrench(state(position=(0.0, 0.02, body.standing_height - 0.01)))
    assert force[2] == pytest.approx(parent.gains["height"].kp * 0.01)
    assert force[1] == pytest.approx(-parent.gains["lateral"].kp * 0.02)
    assert force[0] == 0.0 and np.allclose(torque, 0.0)
    angle = 0.1  # pitched forward about +y: the restoring torque is about -y
    c, s = math.cos(angle), math.sin(angle)
    pitched = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    _, torque = parent.wrench(state(position=(0, 0, body.standing_height), rotation=pitched))
    assert torque[1] == pytest.approx(-parent.gains["pitch"].kp * angle)
    assert torque[0] == pytest.approx(0.0, abs=1e-12)


def test_propulsion_leads_to_the_target_speed_and_strength_scales(infant_parent):
    parent, body = infant_parent
    parent.reset()
    parent.strength = (0.0, 1.0)
    force, _ = parent.wrench(state(position=(0, 0, body.standing_height), velocity=(0.1, 0, 0)))
    assert force[0] == pytest.approx(parent.gains["forward"].kp * 0.4) and force[2] == 0.0
    parent.reset()
    parent.strength = (0.0, 0.5)
    half, _ = parent.wrench(state(position=(0, 0, body.standing_height), velocity=(0.1, 0, 0)))
    assert half[0] == pytest.approx(force[0] / 2)
    parent.strength = (0.0, 0.0)
    assert np.allclose(parent.wrench(state(velocity=(0.1, 0, 0)))[0], 0.0)
    with pytest.raises(ValueError, match="strength"):
        parent.strength = (-1.0, 0.0)


def test_propulsion_turns_the_pelvis_back_to_face_forward(infant_parent):
    parent, body = infant_parent
    gains = parent.gains["yaw"]
    # The infant's body: yaw inertia far below roll and pitch (a tall, narrow body), so the
    # softest loop that settles in 1 s asks for a torque of about 1 % of m g h at 0.3 rad.
    assert (
        body.inertia[2] == pytest.approx(0.0439, abs=1e-3)
        and gains.kp < 0.05 * parent.gains["roll"].kp
    )
    assert gains.achieved["settling_time"] == pytest.approx(1.0, abs=0.02)

    def turned(angle, rate=0.0):
        c, s = math.cos(angle), math.sin(angle)
        yawed = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        upright = body.standing_height
        return state(position=(0, 0, upright), rotation=yawed, omega=(0, 0, rate))

    parent.reset()
    parent.strength = (0.0, 1.0)
    _, torque = parent.wrench(turned(0.2, rate=0.5))  # turned left, and turning on
    assert torque[2] == pytest.approx(-gains.kp * 0.2 - gains.kd * 0.5)
    assert torque[:2] == pytest.approx([0.0, 0.0], abs=1e-12)  # yaw is no lean
    _, back = parent.wrench(turned(math.pi - 0.1))  # nearly about-face: the short way round
    assert back[2] == pytest.approx(-gains.kp * (math.pi - 0.1))
    _, wrapped = parent.wrench(turned(-math.pi + 0.1))
    assert wrapped[2] == pytest.approx(gains.kp * (math.pi - 0.1))
    parent.strength = (1.0, 0.0)  # heading is the leading hand's, not the balance's
    assert parent.wrench(turned(0.2))[1][2] == 0.0


def test_ramped_target_speed():
    parent = ParentSystem({}, 0.3, target_speed=1.0, ramp_time=2.0)
    assert [parent.target_velocity(t) for t in (0.0, 1.0, 5.0)] == [0.0, 0.5, 1.0]


def test_tune_parent_command(capsys, tmp_path):
    figure = tmp_path / "parent.png"
    code = guidewalk.main(
        ["tune-parent", "--robot", "infant-planar", "--json", "--figure", str(figure)]
    )
    result = json.loads(capsys.readouterr().out)
    assert code == 0 and figure.stat().st_size > 10_000
    assert set(result["axes"]) == {"height", "pitch", "forward"}
    height = result["axes"]["height"]
    assert height["loop"] == "position" and height["mass"] == pytest.approx(10.90487, abs=1e-5)
    assert set(height["achieved"]) >= {
        "settling_time",
        "overshoot",
        "damping_ratio",
        "max_force_fraction",
    }
    assert result["axes"]["forward"]["loop"] == "velocity"
    assert height["achieved"]["settling_time"] <= 0.5 * 1.001


def test_tune_parent_infeasible_is_exit_2(capsys):
    code = guidewalk.main(
        ["tune-parent", "--robot", "infant", "--settling-time", "0.05", "--max-force", "0.2"]
    )
    err = capsys.readouterr().err
    assert code == 2 and "binding: settling time 0.05 s versus force limit" in err


def test_parent_is_tuned_for_the_given_walker_and_can_support_only():
    from robots.compass import compass_description, compass_params

    harnack = compass_description(compass_params("harnack"))
    assert body_properties("compass", harnack).mass == pytest.approx(2.0)
    light, heavy = tune_parent("compass", description=harnack), tune_parent("compass")
    assert light["height"].kp == pytest.approx(heavy["height"].kp / 10, rel=1e-3)
    parent = ParentSystem(light, 0.97, target_speed=0.8, strength=(1.0, 0.0), support_only=True)
    kp, kd = light["height"].kp, light["height"].kd
    assert parent.wrench(state(position=(0, 0, 1.0)))[0][2] == 0.0  # above the target: no push
    assert parent.wrench(state(position=(0, 0, 0.95)))[0][2] == pytest.approx(kp * 0.02)
    rising = state(position=(0, 0, 0.96), velocity=(0, 0, 1.0))  # never pulls down
    assert parent.wrench(rising)[0][2] == pytest.approx(max(kp * 0.01 - kd, 0.0))


def test_a_deadband_makes_the_parent_catch_rather_than_hold(infant_parent):
    gains, body = infant_parent[0].gains, infant_parent[1]
    parent = ParentSystem(
        gains,
        body.standing_height,
        0.5,
        strength=(1.0, 0.0),
        deadband={"roll": 0.1, "height": 0.02},
    )
    angle = 0.05  # rolled about +x inside the band, turning fast: no torque, no damping
    c, s = math.cos(angle), math.sin(angle)
    rolled = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    upright = body.standing_height
    _, torque = parent.wrench(state(position=(0, 0, upright), rotation=rolled, omega=(3, 0, 0)))
    assert torque[0] == 0.0
    angle = 0.25  # beyond it: the PD on the 0.15 rad past the band, damping the roll rate
    c, s = math.cos(angle), math.sin(angle)
    rolled = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    _, torque = parent.wrench(state(position=(0, 0, upright), rotation=rolled, omega=(1, 0, 0)))
    assert torque[0] == pytest.approx(-gains["roll"].kp * 0.15 - gains["roll"].kd * 1.0)
    force, _ = parent.wrench(state(position=(0, 0.03, upright - 0.015)))  # height inside band
    assert force[2] == 0.0 and force[1] == pytest.approx(-gains["lateral"].kp * 0.03)
    force, _ = parent.wrench(state(position=(0, 0, upright - 0.05)))
    assert force[2] == pytest.approx(gains["height"].kp * 0.03)
    assert parent.summary()["deadband"] == {"roll": 0.1, "height": 0.02}
    with pytest.raises(ValueError, match="balances height, lateral, roll, pitch"):
        ParentSystem(gains, upright, 0.5, deadband={"forward": 0.1})
    with pytest.raises(ValueError, match="finite and >= 0"):
        ParentSystem(gains, upright, 0.5, deadband={"pitch": -0.1})


def test_the_deadband_option_reaches_the_run_and_a_planar_roll_band_is_refused(tmp_path, capsys):
    out = tmp_path / "run"
    args = ["train", "--robot", "infant", "--steps", "50", "--eval-every", "50", "--no-progress"]
    code = guidewalk.main([*args, "--deadband", "pitch=0.05", "--out", str(out), "--json"])
    assert code == 0 and json.loads((out / "config.json").read_text())["deadband"] == {
        "pitch": 0.05
    }
    planar = tmp_path / "planar"
    args[2] = "infant-planar"
    assert guidewalk.main([*args, "--deadband", "roll=0.05", "--out", str(planar)]) == 2
    assert "the parent balances height, pitch here" in capsys.readouterr().err
    assert not planar.exists()
