"""Tests of sim.recording.rrd and sim.recording: a run's .rrd, read back, and replay."""

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import rerun.blueprint as rrb

from sim import scenario as scenarios
from sim.cli.main import main
from sim.errors import BadInput
from sim.planner.basis_choice import BasisChoice
from sim.recording import follow, geometry, layout, scene, skeleton
from sim.recording import paths as p
from sim.recording import rrd as record
from sim.recording.readback import read_recording
from sim.runs.lipm import simulate_lipm

RERUN = Path(sys.executable).parent / "rerun"


@pytest.fixture(scope="module")
def lipm_run(tmp_path_factory):
    """A 2 s LIPM forward walk, its recording, and the recording read back."""
    scenario = dataclasses.replace(scenarios.load("forward"), duration_s=2.0)
    result = simulate_lipm(scenario, BasisChoice("pulse").build(scenario.config.horizon), "pulse")
    path = tmp_path_factory.mktemp("rec") / "forward-pulse.rrd"
    record.write_recording(result, path)
    return result, path, read_recording(path)


@pytest.mark.parametrize("run", ["lipm_run", "full_run"])
def test_recording_passes_rerun_verify(run, request):
    _, path, _ = request.getfixturevalue(run)
    if not RERUN.is_file():
        pytest.skip("no rerun executable beside the interpreter")
    done = subprocess.run(
        [str(RERUN), "rrd", "verify", str(path)], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr


def test_com_series_reads_back_exactly(lipm_run):
    result, _, contents = lipm_run
    traj = result.trajectory
    for a, axis in enumerate("xy"):
        entity = f"{p.COM_SERIES}/{axis}"
        measured = contents.scalars(entity, f"com {axis} measured [m]")
        reference = contents.scalars(entity, f"com {axis} reference [m]")
        assert measured.shape == traj["t"].shape
        np.testing.assert_allclose(measured, traj["com"][:, a], rtol=0, atol=1e-9)
        np.testing.assert_allclose(reference, traj["com_ref"][:, a], rtol=0, atol=1e-9)
        np.testing.assert_allclose(contents.times_s(entity), traj["t"], rtol=0, atol=1e-9)
    zmp = contents.scalars(f"{p.ZMP_SERIES}/y", "zmp y measured [m]")
    np.testing.assert_allclose(zmp, traj["zmp"][:, 1], rtol=0, atol=1e-9)


def test_one_solve_entry_per_mpc_solve(lipm_run):
    result, _, contents = lipm_run
    stats = [plan.stats for plan in result.plans]
    cycle = contents.scalars(p.SOLVE_MS, "cycle: build + solve [ms]")
    assert len(cycle) == len(result.plans) == 20
    np.testing.assert_allclose(cycle, [s.cycle_ms for s in stats], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(
        contents.scalars(p.QP_SIZE, "QP variables"), [s.n_variables for s in stats]
    )
    period = result.scenario.config.period_s
    np.testing.assert_allclose(
        contents.times_s(p.SOLVE_MS), [pl.k * period for pl in result.plans], atol=1e-9
    )
    assert contents.time_ranges_s[p.MPC_TIME] == pytest.approx((0.0, 1.9))
    assert contents.time_ranges_s[p.SIM_TIME] == pytest.approx((0.0, 1.999))


def test_solves_and_plans_are_on_both_timelines(lipm_run):
    """The layout opens on sim_time: the per-solve entities must be on it too."""
    result, _, contents = lipm_run
    both = (p.MPC_TIME, p.SIM_TIME)
    for entity in (p.SOLVE_MS, p.ITERATIONS, p.FEASIBLE, p.STATUS, p.PLAN_COM, p.PLAN_ZMP):
        assert contents.timelines["/" + entity] == both, entity
        assert contents.rows["/" + entity] == len(result.plans), entity
    assert len(contents.scalars(p.SOLVE_MS, "solver only [ms]")) == len(result.plans)


def test_lipm_recording_has_its_subset_and_no_robot(lipm_run):
    _, _, contents = lipm_run
    entities = set(contents.entity_paths)
    expected = {
        p.COM,
        p.COM_REF,
        p.ZMP,
        p.ZMP_REF,
        p.SUPPORT_POLYGON,
        p.FOOTSTEPS,
        p.PLAN_FOOTHOLDS,
        p.FLOOR,
        p.BASES,
    }
    assert {"/" + e for e in expected} <= entities
    assert not any(e.startswith("/" + p.ROBOT) for e in entities)
    assert "pulse" in contents.texts["/" + p.BASES]


def test_replay_headless_prints_the_summary(lipm_run, monkeypatch, capsys):
    _, path, _ = lipm_run
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert record.replay(path) == 0
    out = capsys.readouterr().out
    assert "MPC: 20 solves, 0 infeasible" in out
    assert "timeline sim_time: 0.000 .. 1.999 s" in out
    assert "median" in out and "p90" in out
    assert "/" + p.COM in out


@pytest.mark.parametrize("content", [b"", b"not a recording at all\n", None])
def test_replay_of_a_bad_file_raises_bad_input(lipm_run, tmp_path, content):
    bad = tmp_path / "bad.rrd"
    if content is None:  # a real recording cut short
        content = lipm_run[1].read_bytes()[:3000]
    bad.write_bytes(content)
    with pytest.raises(BadInput, match="bad.rrd"):
        record.replay(bad)


def test_replay_of_a_missing_or_foreign_file_is_bad_input(tmp_path, capsys):
    with pytest.raises(BadInput, match="not found"):
        record.replay(tmp_path / "missing.rrd")
    other = tmp_path / "run.json"
    other.write_text("{}")
    with pytest.raises(BadInput, match=r"\.rrd"):
        record.replay(other)
    assert main(["replay", str(tmp_path / "missing.rrd")]) == 2
    assert "error:" in capsys.readouterr().err


def test_robot_arrays_are_recorded_when_present(lipm_run, tmp_path):
    """Full-model keys (base, soles, links, forces) become entities; tilt is right."""
    result, _, _ = lipm_run
    traj = dict(result.trajectory)
    n = len(traj["t"])
    tilt = np.radians(5.0)
    quat = np.tile([np.cos(tilt / 2), np.sin(tilt / 2), 0.0, 0.0], (n, 1))  # 5° about x
    traj.update(
        base_pos=traj["com"] + [0.0, 0.0, 0.1],
        base_quat=quat,
        left_sole=np.zeros((n, 3)),
        right_sole=np.zeros((n, 3)),
        link_poses=np.concatenate([np.zeros((n, 2, 3)), np.tile(quat[:, None], (1, 2, 1))], axis=2),
        link_names=np.array(["torso", "head"]),
        left_force=np.ones((n, 3)),
    )
    del traj["waist_yaw"]  # the heading then comes from the base quaternion
    path = tmp_path / "robot.rrd"
    record.write_recording(dataclasses.replace(result, trajectory=traj, model="full"), path)
    contents = read_recording(path)
    entities = set(contents.entity_paths)
    for entity in (
        p.BASE,
        p.SOLES["left"],
        f"{p.LINKS}/torso",
        f"{p.LINKS}/head",
        f"{p.FORCES}/left_force",
    ):
        assert "/" + entity in entities
    np.testing.assert_allclose(contents.scalars(p.BASE_TILT), 5.0, atol=1e-9)
    np.testing.assert_allclose(contents.scalars(p.BASE_HEIGHT), traj["base_pos"][:, 2], atol=1e-9)
    assert len(contents.scalars(f"{p.FORCES}/left_force", 2)) == n


def test_support_polygon_is_one_box_or_the_hull_of_two():
    half = (0.08, 0.04)
    one = geometry.support_polygon(np.array([[1.0, 0.5, np.pi / 2]]), half)
    assert len(one) == 5 and np.allclose(one[0], one[-1])
    np.testing.assert_allclose(np.ptp(one[:, 0]), 0.08, atol=1e-12)  # yawed 90°: width along x
    np.testing.assert_allclose(np.ptp(one[:, 1]), 0.16, atol=1e-12)
    two = geometry.support_polygon(np.array([[0.0, 0.1, 0.0], [0.2, -0.1, 0.0]]), half)
    xy = two[:-1, :2]
    # a hexagon: the two outer corners of each box drop out
    assert len(xy) == 6
    assert xy[:, 0].min() == pytest.approx(-0.08) and xy[:, 0].max() == pytest.approx(0.28)
    area = 0.5 * abs(
        np.dot(xy[:, 0], np.roll(xy[:, 1], 1)) - np.dot(xy[:, 1], np.roll(xy[:, 0], 1))
    )
    assert area > 2 * 0.16 * 0.08  # more than the two boxes: the hull spans the gap


def test_feet_over_time_follows_the_landings():
    steps = np.array([[0.0, 0.0, -0.1, 0.0], [0.0, 0.0, 0.1, 0.0], [1.5, 0.2, -0.1, 0.0]])
    sides = np.array([1, 0, 1])
    feet = geometry.feet_over_time(np.array([0.0, 1.0, 1.5, 2.0]), steps, sides)
    np.testing.assert_array_equal(feet, [[1, 0], [1, 0], [1, 2], [1, 2]])


def test_write_recording_opens_no_viewer_and_no_port(lipm_run, tmp_path, monkeypatch):
    """The writer only writes a file: spawning or serving would fail here."""
    import rerun as rr

    def refuse(*args, **kwargs):
        raise AssertionError("write_recording must not spawn, serve or connect")

    for name in ("spawn", "serve_grpc", "connect_grpc", "serve_web_viewer"):
        monkeypatch.setattr(rr.RecordingStream, name, refuse, raising=False)
    monkeypatch.setattr(subprocess, "Popen", refuse)
    record.write_recording(lipm_run[0], tmp_path / "again.rrd")
    assert (tmp_path / "again.rrd").stat().st_size > 0


TALOS_LINKS = [
    "base_link", "torso_1_link", "torso_2_link", "head_1_link", "head_2_link",
    *[f"arm_left_{i}_link" for i in range(1, 8)], "gripper_left_motor_double_link",
    *[f"arm_right_{i}_link" for i in range(1, 8)], "gripper_right_motor_double_link",
    *[f"leg_left_{i}_link" for i in range(1, 7)], "left_sole_link",
    *[f"leg_right_{i}_link" for i in range(1, 7)], "right_sole_link",
]  # fmt: skip


def test_skeleton_chains_follow_the_talos_body_names():
    chains = {TALOS_LINKS[c[-1]]: [TALOS_LINKS[j] for j in c] for c in skeleton.chains(TALOS_LINKS)}
    assert set(chains) == {
        "left_sole_link", "right_sole_link", "torso_2_link", "head_2_link",
        "gripper_left_motor_double_link", "gripper_right_motor_double_link",
    }  # fmt: skip
    leg = chains["left_sole_link"]
    assert leg == ["base_link", *[f"leg_left_{i}_link" for i in range(1, 7)], "left_sole_link"]
    assert chains["gripper_right_motor_double_link"][:2] == ["torso_2_link", "arm_right_1_link"]
    assert chains["head_2_link"] == ["torso_2_link", "head_1_link", "head_2_link"]
    assert skeleton.chains(["pelvis", "thigh", "shin"]) == []  # no numbered family: no lines
    assert skeleton.chains(["spine_2", "spine_1"]) == [[1, 0]]  # any family is a chain


def test_trails_end_at_the_point_and_reach_back():
    xyz = np.column_stack([np.arange(300) * 0.01, np.zeros(300), np.zeros(300)])  # 1 m/s
    trails = scene.trails(xyz)
    assert trails.shape[0] == 300
    np.testing.assert_array_equal(trails[:, -1], xyz)
    np.testing.assert_allclose(trails[-1, -1, 0] - trails[-1, 0, 0], scene.TRAIL_S)
    np.testing.assert_array_equal(trails[0], np.repeat(xyz[:1], trails.shape[1], axis=0))


def _views(container) -> list:
    """The views of a blueprint container, depth first."""
    if hasattr(container, "origin"):
        return [container]
    return [view for item in container.contents for view in _views(item)]


def _world(blueprint):
    """The 3D world view of a blueprint."""
    views = _views(blueprint.root_container)
    (world,) = [v for v in views if v.origin == p.WORLD and v.name == "world (z up, m)"]
    return world


def _eye(blueprint) -> tuple[list, list]:
    """The 3D view's look target and eye position."""
    eye = _world(blueprint).properties["EyeControls3D"]
    return (
        eye.look_target.as_arrow_array().to_pylist()[0],
        eye.position.as_arrow_array().to_pylist()[0],
    )


def _target_frame(view) -> str | None:
    info = view.properties.get("SpatialInformation")
    return None if info is None else info.target_frame.as_arrow_array().to_pylist()[0]


def test_the_3d_views_follow_the_walk_in_the_follow_frame(full_run):
    result, path, contents = full_run
    bp = layout.for_trajectory(result.trajectory)
    views = [v for v in _views(bp.root_container) if type(v).__name__ == "Spatial3DView"]
    assert len(views) == 2 and all(_target_frame(v) == follow.TARGET_FRAME for v in views)
    target, eye = _eye(bp)
    np.testing.assert_allclose(target, (0.0, 0.0, layout.LOOK_HEIGHT_M), rtol=1e-6)
    np.testing.assert_allclose(np.subtract(eye, target), layout.EYE_OFFSET_M, rtol=1e-6)
    # the recording moves the follow frame with the base
    assert "/" + p.FOLLOW in contents.entity_paths
    # nothing to follow: eyes on the origin of the world
    still = layout.for_trajectory({})
    assert _target_frame(_world(still)) is None
    np.testing.assert_allclose(_eye(still)[0], (0.0, 0.0, layout.LOOK_HEIGHT_M), rtol=1e-6)


def test_the_follow_point_is_the_path_without_its_sway():
    t = np.arange(0.0, 6.0, 0.01)
    path = np.column_stack([0.2 * t, 0.05 * np.sin(2.0 * np.pi * t / 1.6), np.ones_like(t)])
    points = follow.centred_average(path, 0.01)
    middle = slice(100, -100)
    np.testing.assert_allclose(points[middle, 0], path[middle, 0], atol=1e-3)
    assert np.abs(points[middle, 1]).max() < 0.003  # the step's sway averaged out
    assert np.all(points[:, 2] == 0.0)
    live = follow.LowPass()(t, path)
    assert np.abs(live[200:, 1]).max() < 0.03 and live[-1, 0] > 0.2 * 6.0 - 0.25


def test_a_recording_opens_paused(full_run):
    from rerun.chunk import RrdReader

    _, path, _ = full_run
    reader = RrdReader(path)
    panel = [
        chunk.to_record_batch()
        for chunk in reader.stream(store=reader.blueprints()[0])
        if str(chunk.entity_path) == "/time_panel"
    ]
    assert panel, "no time panel in the blueprint"
    batch = panel[-1]
    paused = rrb.components.PlayState.Paused.value
    assert batch.column("TimePanelBlueprint:play_state").to_pylist()[-1] == [paused]
    assert batch.column("TimePanelBlueprint:timeline").to_pylist()[-1] == [p.SIM_TIME]


@pytest.fixture(scope="module")
def full_run(tmp_path_factory):
    """A 0.5 s Talos forward walk in MuJoCo, its recording, and the recording read back."""
    from sim.runs.full import simulate_full

    scenario = dataclasses.replace(scenarios.load("forward"), duration_s=0.5)
    result = simulate_full(scenario, BasisChoice("pulse").build(16))
    path = tmp_path_factory.mktemp("rec") / "forward-full.rrd"
    record.write_recording(result, path)
    return result, path, read_recording(path)


def test_full_run_draws_the_skeleton_every_scene_tick(full_run):
    from rerun.chunk import RrdReader

    result, path, contents = full_run
    traj = result.trajectory
    ticks = len(scene.decimated(traj, scene.SCENE_PERIOD_S)["t"])
    assert ticks == 50  # 0.5 s at 100 Hz
    assert contents.rows["/" + p.SKELETON] == ticks
    assert contents.timelines["/" + p.SKELETON] == (p.SIM_TIME,)
    reader = RrdReader(path)
    strips_per_row = np.concatenate(
        [
            pa_lengths(chunk.to_record_batch().column("LineStrips3D:strips"))
            for chunk in reader.stream(store=reader.recordings()[0])
            if chunk.entity_path == "/" + p.SKELETON and not chunk.is_static
        ]
    )
    np.testing.assert_array_equal(strips_per_row, len(skeleton.chains(traj["link_names"])))
    assert len(skeleton.chains(traj["link_names"])) == 6  # 2 legs, 2 arms, torso, head
    for entity in (p.BASE, p.SOLES["left"], p.ZMP_MARGIN, p.DCM_ERROR, p.COM_TRAIL):
        assert "/" + entity in contents.entity_paths, entity


def test_full_run_logs_each_links_mesh_once_under_the_link(full_run):
    """One static Mesh3D per link with a mesh, under the link's moving transform."""
    from rerun.chunk import RrdReader

    result, path, contents = full_run
    mesh_entities = {
        f"/{scene.link_entity(name)}/{p.LINK_MESH}": mesh
        for name, mesh in result.link_meshes.items()
    }
    assert len(mesh_entities) == 33
    assert set(mesh_entities) <= set(contents.entity_paths)
    assert not set(mesh_entities) & set(contents.rows)  # static: no rows on any timeline
    reader = RrdReader(path)
    logged = {
        chunk.entity_path: chunk.to_record_batch()
        for chunk in reader.stream(store=reader.recordings()[0])
        if chunk.entity_path in mesh_entities
    }
    assert set(logged) == set(mesh_entities)
    for entity, batch in logged.items():
        mesh = mesh_entities[entity]
        assert batch.num_rows == 1
        xyz = batch.column("Mesh3D:vertex_positions")[0].values.flatten().to_numpy()
        np.testing.assert_array_equal(xyz.reshape(-1, 3), mesh.vertices.astype(np.float32))
        assert len(batch.column("Mesh3D:triangle_indices")[0]) == len(mesh.triangles)
        assert len(batch.column("Mesh3D:vertex_normals")[0]) == len(mesh.vertices)
        link = entity.rsplit("/", 1)[0]
        assert contents.rows[link] == len(scene.decimated(result.trajectory, 0.01)["t"])


def pa_lengths(column):
    """Lengths of an arrow list column's rows."""
    import pyarrow.compute as pc

    return pc.list_value_length(column).to_numpy(zero_copy_only=False)


def test_the_layout_of_a_run_stopped_before_its_first_tick():
    """Ctrl-C before the loop starts: nothing to scale the plots on, a layout all the same."""
    empty = {
        "t": np.zeros(0),
        "com": np.zeros((0, 3)),
        "zmp": np.zeros((0, 2)),
        "zmp_margin": np.zeros(0),
    }
    assert layout.ranges_of(empty) == {}
    assert layout.value_range(np.zeros(0)) is None
    layout.for_trajectory(empty, solve_ms=[])
