"""Tests of sim.recording.figure: the README picture is drawn; the meshes stand on the feet."""

import dataclasses

import numpy as np
import pytest

from sim import scenario as scenarios
from sim.errors import BadInput
from sim.planner.basis_choice import BasisChoice
from sim.recording import figure
from sim.runs.full import simulate_full

INSTANT_S = 0.75  # inside a 1 s walk


@pytest.fixture(scope="module")
def short_run():
    scenario = dataclasses.replace(scenarios.load("forward"), duration_s=1.0)
    result = simulate_full(scenario, BasisChoice("pulse").build(scenario.config.horizon), "pulse")
    assert result.end == "completed"
    return result


def test_the_figure_is_written(short_run, tmp_path):
    pytest.importorskip("matplotlib")
    path = figure.draw_figure(short_run, tmp_path / "figure.png", INSTANT_S)
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(data) > 20_000  # three panels and a robot, not an empty canvas


def test_placed_meshes_stand_on_the_logged_feet(short_run):
    """The foot links' meshes, placed by link_poses at a tick, sit on that tick's soles."""
    traj = short_run.trajectory
    tick = figure.tick_at(traj, INSTANT_S)
    placed = figure.placed_meshes(short_run.link_meshes, traj, tick)
    for side in ("left", "right"):
        vertices, normals = placed[f"leg_{side}_6_link"]
        sole = traj[f"{side}_sole"][tick]
        assert abs(vertices[:, 2].min() - sole[2]) < 0.01  # the sole's underside
        bottom = vertices[vertices[:, 2] < sole[2] + 0.01]
        centre = (bottom.min(axis=0) + bottom.max(axis=0)) / 2
        assert np.linalg.norm(centre[:2] - sole[:2]) < 0.03
        np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-5)
    head = placed["head_2_link"][0]
    assert 1.3 < head[:, 2].max() < 1.8  # Talos is about 1.6 m tall when it walks


def test_only_faces_towards_the_camera_are_drawn_and_lit(short_run):
    traj = short_run.trajectory
    placed = figure.placed_meshes(short_run.link_meshes, traj, figure.tick_at(traj, INSTANT_S))
    total = sum(len(mesh.triangles) for mesh in short_run.link_meshes.values())
    corners, colours = figure.shaded_faces(short_run.link_meshes, placed, np.array([1.0, 0, 0]))
    assert 0.3 * total < len(corners) < 0.7 * total  # about half of a closed surface faces it
    assert corners.shape[1:] == (3, 3) and colours.shape == (len(corners), 3)
    assert colours.min() >= 0.0 and colours.max() <= 1.0
    fewer, _ = figure.shaded_faces(short_run.link_meshes, placed, np.array([1.0, 0, 0]), 1000)
    assert len(fewer) == 1000


def test_an_instant_outside_the_run_is_refused(short_run):
    with pytest.raises(BadInput, match="outside the run"):
        figure.tick_at(short_run.trajectory, 2.75)


def test_a_bad_scenario_exits_2(capsys):
    pytest.importorskip("matplotlib")
    assert figure.main(["no-such-scenario"]) == 2
    assert "unknown scenario" in capsys.readouterr().err
