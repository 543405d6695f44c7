"""Robots: one description each, whose Pinocchio and MuJoCo models agree; the infant is MIMo's."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

import guidewalk
from rl.profiles import PROFILES
from robots.analysis import analyze_robot, mujoco_check, random_state
from robots.description import Body, Inertial, RobotDescription
from robots.infant import infant_description
from robots.mimo import ENV_VAR, mimo_description
from robots.mjcf import mujoco_model, mujoco_state, pinocchio_state
from robots.registry import ROBOTS, get_robot

TOLERANCE = 1e-6


@pytest.fixture(params=list(ROBOTS))
def robot_and_description(request: pytest.FixtureRequest):
    robot = get_robot(request.param)
    if robot.name == "mimo":
        return robot, mimo_description(request.getfixturevalue("mimo_assets"))
    return robot, robot.description()


def test_pinocchio_and_mujoco_agree(robot_and_description) -> None:
    _, description = robot_and_description
    check = mujoco_check(description, states=8, seed=1)
    assert check["max_rel_error_M"] < TOLERANCE
    assert check["max_rel_error_bias"] < TOLERANCE


def test_mjcf_compiles_with_the_pinocchio_layout(robot_and_description) -> None:
    robot, description = robot_and_description
    model = description.pinocchio_model()
    mj = mujoco_model(description, slope=0.05, timestep=0.001, integrator="RK4")
    assert (mj.nq, mj.nv) == (model.nq, model.nv)
    assert model.nv == robot.dof == description.nv
    names = [mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(mj.njnt)]
    assert names == list(model.names[1:])
    motors = [j for j in description.joints if j.torque_limit is not None and j.kind != "free"]
    assert mj.nu == len(motors)
    np.testing.assert_allclose(mj.actuator_gear[:, 0], [j.torque_limit for j in motors])
    np.testing.assert_array_equal(mj.actuator_ctrlrange, np.tile([-1.0, 1.0], (mj.nu, 1)))
    assert mj.opt.timestep == 0.001 and mj.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4


def test_standing_configuration_puts_the_feet_on_the_floor_in_both_simulators(
    robot_and_description,
) -> None:
    robot, description = robot_and_description
    model = description.pinocchio_model()
    data = model.createData()
    q = robot.standing_configuration(description)
    pin.framesForwardKinematics(model, data, q)
    feet = np.array([data.oMf[model.getFrameId(s)].translation for s in robot.foot_sites])
    assert feet[:, 2].min() == pytest.approx(0.0, abs=1e-12)
    assert model.existFrame(robot.pelvis)
    mj = mujoco_model(description)
    mj_data = mujoco.MjData(mj)
    mj_data.qpos[:], _ = mujoco_state(description, q, np.zeros(model.nv))
    mujoco.mj_kinematics(mj, mj_data)
    mj_feet = np.array([mj_data.site(s).xpos for s in robot.foot_sites])
    np.testing.assert_allclose(mj_feet, feet, atol=1e-12)


def test_free_joint_state_conversion_round_trips() -> None:
    description = infant_description()
    rng = np.random.default_rng(3)
    q, v = random_state(description, rng)
    qpos, qvel = mujoco_state(description, q, v)
    np.testing.assert_allclose(qpos[3:7], [q[6], *q[3:6]])  # w x y z
    back_q, back_v = pinocchio_state(description, qpos, qvel)
    np.testing.assert_allclose(back_q, q)
    np.testing.assert_allclose(back_v, v)
    # MuJoCo's free-joint linear velocity is the world-frame velocity of the body origin.
    model = description.pinocchio_model()
    data = model.createData()
    pin.forwardKinematics(model, data, q, v)
    world = pin.getVelocity(model, data, 1, pin.LOCAL_WORLD_ALIGNED).linear
    np.testing.assert_allclose(qvel[:3], world)


def test_slope_tilts_the_floor_down_towards_plus_x() -> None:
    mj = mujoco_model(get_robot("compass").description(), slope=0.1)
    data = mujoco.MjData(mj)
    mujoco.mj_kinematics(mj, data)
    normal = data.geom("floor").xmat.reshape(3, 3)[:, 2]
    np.testing.assert_allclose(normal, [math.sin(0.1), 0.0, math.cos(0.1)], atol=1e-15)
    with pytest.raises(ValueError, match="slope"):
        mujoco_model(get_robot("compass").description(), slope=-0.1)


def test_point_masses_get_only_the_inertia_floor() -> None:
    mj = mujoco_model(get_robot("compass").description())
    assert mj.body_inertia[1:].max() < 1e-11


def test_bodies_must_be_listed_depth_first() -> None:
    mass = Inertial(1.0)
    bodies = (Body("a", None, inertial=mass), Body("b", "a"), Body("c", None), Body("d", "a"))
    with pytest.raises(ValueError, match="depth-first"):
        RobotDescription("bad", bodies)


def test_unknown_robot_lists_the_choices() -> None:
    with pytest.raises(ValueError, match="compass, infant-planar, infant, bolt, talos_legs, mimo"):
        get_robot("asimo")


def test_mimo_needs_its_assets(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(ENV_VAR, raising=False)
    with pytest.raises(FileNotFoundError, match=ENV_VAR):
        mimo_description()
    with pytest.raises(FileNotFoundError, match=r"MIMo_model\.xml"):
        mimo_description(tmp_path)


def test_robots_command_lists_every_robot(capsys: pytest.CaptureFixture[str]) -> None:
    assert guidewalk.main(["robots", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)["robots"]
    assert [(r["name"], r["env_id"], r["dof"]) for r in listed] == [
        (r.name, PROFILES[r.name].env_id if r.name in PROFILES else None, r.dof)
        for r in ROBOTS.values()
    ]


def test_analyze_robot_reports_the_infant() -> None:
    result = analyze_robot("infant", states=2)
    assert result["total_mass"] == pytest.approx(10.90487)
    assert result["leg_length"] == pytest.approx(0.329)
    assert 0.3 < result["standing_com_height"] < 0.5
    assert result["mujoco_check"]["max_rel_error_M"] < TOLERANCE
    assert len(result["standing_gravity_torques"]) == 12


# --- The infant's sign convention ----------------------------------------------------------------


def _sole_after(joint: str, angle: float, side: str = "left") -> np.ndarray:
    """How far `side`'s sole moves when `joint` alone turns by `angle` from the straight pose."""
    model = infant_description().pinocchio_model()
    data = model.createData()
    sole = model.getFrameId(f"{side}_sole")
    q = pin.neutral(model)
    pin.framesForwardKinematics(model, data, q)
    start = data.oMf[sole].translation.copy()
    q[model.joints[model.getJointId(f"{side}_{joint}")].idx_q] = angle
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[sole].translation - start


@pytest.mark.parametrize("side", ["left", "right"])
def test_infant_joint_signs(side: str) -> None:
    outward = 1.0 if side == "left" else -1.0
    assert _sole_after("hip_flexion", 0.3, side)[0] > 0.05  # foot forward
    assert _sole_after("knee", -0.3, side)[0] < -0.02  # knee flexion: foot back
    assert outward * _sole_after("hip_abduction", 0.3, side)[1] > 0.05  # away from the midline
    assert outward * _sole_after("hip_rotation", 0.3, side)[1] > 0.0  # toes turn outwards
    planar = infant_description(planar=True).pinocchio_model()
    assert [planar.names[j] for j in range(4, 7)] == [
        "left_hip_flexion",
        "left_knee",
        "left_ankle_flexion",
    ]


# --- The infant against MIMo's own files ---------------------------------------------------------

MIMO_JOINTS = {
    # infant joint: (MIMo joint, sign relating the two angles)
    "hip_flexion": ("hip1", -1.0),
    "hip_abduction": ("hip2", -1.0),
    "hip_rotation": ("hip3", 1.0),
    "knee": ("knee", 1.0),
    "ankle_flexion": ("foot1", 1.0),
    "ankle_inversion": ("foot2", 1.0),
}


def _mimo_tree(mimo_assets: Path) -> tuple[ET.Element, ET.Element]:
    """MIMo_model.xml's and MIMo_meta.xml's roots."""
    model, meta = (ET.parse(mimo_assets / "mimo" / f"MIMo_{p}.xml") for p in ("model", "meta"))
    return model.getroot(), meta.getroot()


def _floats(text: str) -> list[float]:
    return [float(x) for x in text.split()]


def _mass(element: ET.Element) -> float:
    return sum(float(g.get("mass")) for g in element.iter("geom"))


def test_infant_masses_match_mimo(mimo_assets: Path) -> None:
    body, _ = _mimo_tree(mimo_assets)
    description = infant_description()
    assert description.total_mass == pytest.approx(_mass(body), rel=1e-9)
    bodies = {b.get("name"): b for b in body.iter("body")}
    own = {name: sum(float(g.get("mass")) for g in b.findall("geom")) for name, b in bodies.items()}
    for side in ("left", "right"):
        assert description.body(f"{side}_thigh").inertial.mass == pytest.approx(
            own[f"{side}_upper_leg"]
        )
        assert description.body(f"{side}_shank").inertial.mass == pytest.approx(
            own[f"{side}_lower_leg"]
        )
        assert description.body(f"{side}_foot").inertial.mass == pytest.approx(
            _mass(bodies[f"{side}_foot"])
        )
    assert description.body("upper_body").inertial.mass == pytest.approx(
        _mass(bodies["lower_body"])
    )


def test_infant_leg_segments_match_mimo(mimo_assets: Path) -> None:
    body, _ = _mimo_tree(mimo_assets)
    bodies = {b.get("name"): b for b in body.iter("body")}
    ankle = _floats(bodies["left_foot"].find("joint").get("pos"))
    mimo = {
        "hip": _floats(bodies["left_upper_leg"].get("pos")),
        "knee": _floats(bodies["left_lower_leg"].get("pos")),
        "ankle": np.add(_floats(bodies["left_foot"].get("pos")), ankle),
    }
    description = infant_description()
    np.testing.assert_allclose(description.body("left_thigh").pos, mimo["hip"])
    np.testing.assert_allclose(description.body("left_shank").pos, mimo["knee"])
    np.testing.assert_allclose(description.body("left_foot").pos, mimo["ankle"])
    box = next(g for g in bodies["left_foot"].findall("geom") if g.get("type") == "box")
    sole_below_ankle = ankle[2] + _floats(box.get("size"))[2]
    assert description.body("left_foot").sites[0].pos[2] == pytest.approx(-sole_below_ankle)


def test_infant_joint_ranges_and_torques_match_mimo(mimo_assets: Path) -> None:
    body, meta = _mimo_tree(mimo_assets)
    ranges = {j.get("name"): np.radians(_floats(j.get("range"))) for j in body.iter("joint")}
    gears = {m.get("joint"): float(m.get("gear")) for m in meta.find("actuator").iter("motor")}
    joints = {j.name: j for j in infant_description().joints}
    for side in ("left", "right"):
        for name, (mimo_name, sign) in MIMO_JOINTS.items():
            joint = joints[f"{side}_{name}"]
            mimo_range = sorted(sign * ranges[f"robot:{side}_{mimo_name}"])
            np.testing.assert_allclose(joint.range, mimo_range, err_msg=joint.name)
            assert joint.torque_limit == gears[f"robot:{side}_{mimo_name}"]


def test_mimo_keeps_only_its_leg_joints(mimo_assets: Path) -> None:
    description = mimo_description(mimo_assets)
    assert description.total_mass == pytest.approx(10.90487)
    assert [j.name for j in description.joints][:2] == ["root", "robot:right_hip1"]
    assert len(description.joints) == 17
    assert all(j.torque_limit for j in description.joints[1:])
