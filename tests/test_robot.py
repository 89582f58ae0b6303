"""The Pinocchio model, its half-sitting posture, and its agreement with the MuJoCo model."""

import importlib.metadata
import sys
from importlib.resources import files
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from sim.robot import build_mjcf
from sim.robot import model as robot_module
from sim.robot.model import (
    MESH_DIR,
    ROBOT_DIR,
    RobotDataNotFound,
    load_robot,
    share_dir,
    urdf_path,
)
from sim.world.physics import SCENE_PATH, load_model

SEED = 20240603


@pytest.fixture(scope="module")
def robot():
    return load_robot()


@pytest.fixture(scope="module")
def mj():
    model = load_model(SCENE_PATH)
    return model, mujoco.MjData(model)


def random_configuration(robot, rng):
    """Joints uniform within their limits, base anywhere with any orientation."""
    model = robot.model
    q = robot.q_half_sitting.copy()
    lower, upper = model.lowerPositionLimit[7:], model.upperPositionLimit[7:]
    q[7:] = rng.uniform(lower, upper)
    q[:3] = rng.uniform(-1.0, 1.0, 3)
    q[3:7] = pin.Quaternion(pin.exp3(rng.uniform(-np.pi, np.pi, 3))).coeffs()
    return q


def mujoco_kinematics(robot, mj, q):
    model, data = mj
    data.qpos[:] = robot.mujoco_from_pinocchio_q(q)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    return model, data


def test_share_dir_found_from_the_installed_distribution():
    assert urdf_path().is_file()
    assert (share_dir() / "robots" / "talos_data" / "srdf" / "talos.srdf").is_file()
    # it comes from the installed package (a venv may live inside the checkout, as CI's does)
    installed = Path(
        importlib.metadata.distribution("example-robot-data").locate_file("")
    ).resolve()
    assert share_dir().resolve().is_relative_to(installed)
    assert not share_dir().resolve().is_relative_to(ROBOT_DIR)


def test_missing_robot_data_raises_a_clear_error(monkeypatch):
    def not_installed(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(robot_module.importlib.metadata, "distribution", not_installed)
    monkeypatch.setattr(sys, "path", [])
    share_dir.cache_clear()
    try:
        with pytest.raises(RobotDataNotFound, match="pip install example-robot-data"):
            share_dir()
    finally:
        share_dir.cache_clear()


def test_models_have_the_same_mass(robot, mj):
    model, _ = mj
    assert robot.mass_kg == pytest.approx(90.272, abs=1e-3)
    assert abs(model.body_subtreemass[model.body("base_link").id] - robot.mass_kg) < 1e-3


def test_half_sitting_stands_on_the_ground(robot):
    left, right = robot.sole_placements(robot.q_half_sitting)
    for sole in (left, right):
        assert abs(sole.translation[2]) < 1e-9
        tilt = np.arccos(np.clip(sole.rotation[2, 2], -1.0, 1.0))
        assert np.degrees(tilt) < 0.2  # the SRDF rolls both ankles by 0.0017 rad
    assert left.translation[1] == pytest.approx(0.085, abs=1e-4)
    assert right.translation[1] == pytest.approx(-0.085, abs=1e-4)
    assert np.allclose(left.translation[:2] + right.translation[:2], 0.0, atol=1e-12)
    assert robot.com_height_m == pytest.approx(0.877, abs=2e-3)
    assert robot.q_half_sitting[2] == pytest.approx(1.01927, abs=1e-4)  # the SRDF's base


def test_half_sitting_joints_come_from_the_srdf(robot):
    names = robot.actuated_joint_names
    q = robot.q_half_sitting[7:]
    assert len(names) == 32
    assert q[names.index("leg_left_4_joint")] == pytest.approx(0.859395)
    assert q[names.index("arm_right_4_joint")] == pytest.approx(-0.525366)


@pytest.mark.parametrize("sample", range(6))
def test_com_and_soles_agree_with_mujoco(robot, mj, sample):
    rng = np.random.default_rng([SEED, sample])
    q = robot.q_half_sitting if sample == 0 else random_configuration(robot, rng)
    model, data = mujoco_kinematics(robot, mj, q)
    assert np.abs(data.subtree_com[model.body("base_link").id] - robot.com(q)).max() < 1e-3
    for side, placement in zip(("left", "right"), robot.sole_placements(q), strict=True):
        site = model.site(f"{side}_sole").id
        assert np.abs(data.site_xpos[site] - placement.translation).max() < 1e-3
        assert np.abs(data.site_xmat[site].reshape(3, 3) - placement.rotation).max() < 1e-6


def test_configuration_maps_round_trip(robot):
    rng = np.random.default_rng(SEED)
    q = random_configuration(robot, rng)
    qpos = robot.mujoco_from_pinocchio_q(q)
    assert np.array_equal(qpos[3:7], [q[6], q[3], q[4], q[5]])  # w x y z
    assert np.array_equal(robot.pinocchio_from_mujoco_q(qpos), q)
    names = robot.actuated_joint_names
    for i, name in enumerate(robot.mujoco_actuated_joint_names):
        assert qpos[7 + i] == q[7 + names.index(name)]


def test_velocity_maps_round_trip_and_mean_the_same_motion(robot, mj):
    rng = np.random.default_rng(SEED + 1)
    q = random_configuration(robot, rng)
    v = rng.normal(size=robot.model.nv)
    qpos = robot.mujoco_from_pinocchio_q(q)
    qvel = robot.mujoco_from_pinocchio_v(q, v)
    assert np.allclose(robot.pinocchio_from_mujoco_v(qpos, qvel), v, atol=1e-12)
    # the sole's world-frame velocity is the same in both simulators
    model, data = mj
    data.qpos[:], data.qvel[:] = qpos, qvel
    mujoco.mj_forward(model, data)
    pin.forwardKinematics(robot.model, robot.data, q, v)
    for side, frame in (("left", robot.left_sole_frame_id), ("right", robot.right_sole_frame_id)):
        twist = np.zeros(6)  # MuJoCo: angular then linear
        mujoco.mj_objectVelocity(
            model, data, mujoco.mjtObj.mjOBJ_SITE, model.site(f"{side}_sole").id, twist, 0
        )
        expected = pin.getFrameVelocity(robot.model, robot.data, frame, pin.LOCAL_WORLD_ALIGNED)
        assert np.allclose(twist[3:], expected.linear, atol=1e-9)
        assert np.allclose(twist[:3], expected.angular, atol=1e-9)


def test_build_reproduces_the_committed_mjcf():
    generated = build_mjcf.generate()
    assert set(generated) == {"talos.xml", "scene.xml"}
    for name, text in generated.items():
        committed = (ROBOT_DIR / name).read_text()
        assert text == committed, f"{name} differs: run `python -m sim.robot.build_mjcf`"
        # no absolute path: the files load wherever the package is installed
        assert str(share_dir()) not in text and 'file="/' not in text
        assert 'meshdir="/' not in text


def test_the_packaged_meshes_are_the_urdf_meshes_the_mjcf_uses():
    sources = build_mjcf.mesh_sources((ROBOT_DIR / "talos.xml").read_text())
    packaged = {
        p.relative_to(MESH_DIR).as_posix(): p
        for p in MESH_DIR.rglob("*")
        if p.suffix in build_mjcf.MESH_SUFFIXES
    }
    assert len(sources) == 41 and set(packaged) == set(sources)
    for relative, source in sources.items():
        assert packaged[relative].read_bytes() == source.read_bytes(), relative
    assert "Apache License" in (MESH_DIR / "LICENSE").read_text()
    assert "pal-robotics/talos_robot" in (MESH_DIR / "README.md").read_text()


def test_stock_mujoco_loads_the_packaged_scene(robot):
    scene = Path(str(files("sim.robot") / "talos" / "scene.xml"))
    assert scene == SCENE_PATH and scene.is_file()
    model = mujoco.MjModel.from_xml_path(str(scene))
    # MuJoCo writes the fused links' masses with 6 significant digits (torso_2_link
    # 17.56011 -> 17.5601 kg, the arms' 7th links alike): 0.012 g below Pinocchio's in all
    assert abs(sum(model.body_mass) - robot.mass_kg) < 2e-5
    assert sum(model.body_mass) == pytest.approx(90.27, abs=5e-3)
    assert model.nmesh == 60 and model.nmeshvert == 82786
    # the meshes come from the package, not from example-robot-data
    paths = bytes(model.paths).decode().split("\0")
    mesh_files = [path for path in paths if path]
    assert mesh_files and all(Path(f).resolve().is_relative_to(MESH_DIR) for f in mesh_files)


def test_the_soles_collide_with_each_other_and_nothing_else_of_the_legs(mj):
    model, _ = mj
    data = mujoco.MjData(model)
    pair = [
        (model.geom(int(a)).name, model.geom(int(b)).name)
        for a, b in zip(model.pair_geom1, model.pair_geom2, strict=True)
    ]
    assert pair == [("left_sole_box", "right_sole_box")]
    # legs crossed in the air (hip rolls inward): the soles interpenetrate, the legs too
    data.qpos[2] = 3.0
    data.joint("leg_left_2_joint").qpos = -0.1
    data.joint("leg_right_2_joint").qpos = 0.1
    mujoco.mj_forward(model, data)
    touching = {
        tuple(sorted((model.geom(int(c.geom1)).name, model.geom(int(c.geom2)).name)))
        for c in data.contact[: data.ncon]
    }
    assert touching == {("left_sole_box", "right_sole_box")}
