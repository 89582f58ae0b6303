from importlib.resources import files
from pathlib import Path

import numpy as np
import pytest

from sim import scenario as scenarios
from sim.errors import ScenarioError


def write(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_shipped_scenarios_load_with_the_papers_commands():
    assert scenarios.load("forward").commands[0].velocity == (0.2, 0.0, 0.0)
    assert scenarios.load("sidewalk").commands[0].velocity == (0.0, 0.2, 0.0)
    assert scenarios.load("turn").commands[0].velocity == (0.2, 0.0, 0.2)
    forward = scenarios.load("forward")
    assert forward.duration_s == 6.0 and forward.walking_until_s == 4.0
    assert np.allclose(forward.command_at([0.0, 3.99, 4.0]), [[0.2, 0, 0], [0.2, 0, 0], [0, 0, 0]])


GOOD = "duration_s = 2.0\n[[command]]\nstart_s = 0.0\nend_s = 1.0\nvelocity = [0.1, 0.0, 0.0]\n"


@pytest.mark.parametrize(
    "text, message",
    [
        ("duration_s = = 2", "not valid TOML"),
        ("description = 'x'", "missing key 'duration_s'"),
        (GOOD + "speed = 3\n", "unknown key"),
        ("duration_s = 'long'", "must be a number"),
        ("duration_s = nan", "positive finite"),
        ("duration_s = inf", "positive finite"),
        ("duration_s = -1.0", "positive finite"),
        ("duration_s = 0", "positive finite"),
        (GOOD.replace("end_s = 1.0", "end_s = 0.0"), "start_s < end_s"),
        (GOOD.replace("[0.1, 0.0, 0.0]", "[0.1, 0.0]"), "velocity must be"),
        (GOOD.replace("[0.1, 0.0, 0.0]", "[nan, 0.0, 0.0]"), "finite"),
        (GOOD.replace("[0.1, 0.0, 0.0]", "[0.9, 0.0, 0.0]"), "beyond what the gait allows"),
        (GOOD.replace("[0.1, 0.0, 0.0]", "[0.0, 0.5, 0.0]"), "beyond what the gait allows"),
        (GOOD + "[gait]\nsingle_support_s = 0.75\n", "multiple of"),
        (GOOD + "[gait]\nsingle_support_s = -0.7\n", "must not be negative"),
        (GOOD + "[gait]\nswing = 1\n", "unknown key"),
        (GOOD + "[gait]\nfirst_swing = 'middle'\n", "first_swing"),
        (GOOD + "[weights]\ncop = 'high'\n", "must be a number"),
        (
            GOOD + "[[push]]\ntime_s = 1.0\nduration_s = 0.0\nforce_n = [0, 9, 0]\n",
            "positive finite",
        ),
        (GOOD + "[[push]]\ntime_s = 1.0\nduration_s = 0.1\nforce_n = [0, 9]\n", "force_n must be"),
        (GOOD + "[model]\nfriction = -0.5\n", "must be positive"),
        (GOOD + "[model]\nsensing_delay_ms = 1.5\n", "non-negative integer"),
        (GOOD + "[control]\nestimation = 'psychic'\n", "estimation must be"),
        (GOOD + "[control]\nik_backend = 'fortran'\n", "ik_backend must be 'auto'"),
        (GOOD + "[control]\nstep_timing = 1\n", "must be true or false"),
        (GOOD + "[control]\nmin_single_support_s = 0.9\n", "at most max_single_support_s"),
        (GOOD + "[control]\nswing_speed_m_s = 0.0\n", "swing_speed_m_s must be positive"),
        (GOOD + "[control]\nlanding_load_n = -1.0\n", "must not be negative"),
        (GOOD + "[control]\nswing_early_height_power = 0.5\n", "must be at least 1"),
        (GOOD + "[control]\nrecovery_transfer_s = 0.0\n", "recovery_transfer_s = 0 must be"),
        (GOOD + "[control]\nrecovery_capture = 'yes'\n", "must be true or false"),
        (GOOD + "[control]\nrecovery_reach_scale = 0.5\n", "must be at least 1"),
        (GOOD + "[control]\nrecovery_backward_scale = 0.5\n", "must be 0"),
        (GOOD + "[control]\nrecovery_swing_flat_s = 0.15\n", "below half of"),
        ("duration_s = 6.05\n", "multiple of the 0.1 s MPC period"),
        (GOOD + "[[command]]\nstart_s = 0.5\nend_s = 1.5\nvelocity = [0.0, 0.1, 0.0]\n", "overlap"),
        (GOOD + "[polygon]\nmargin_m = 0.07\n", "leaves no room"),
        (GOOD + "[hull]\nwidth_min_m = 0.5\n", "below its"),
        (GOOD + "[weights]\nvelocity = -1.0\n", "must not be negative"),
    ],
)
def test_bad_scenarios_say_what_is_wrong(tmp_path, text, message):
    with pytest.raises(ScenarioError, match=message):
        scenarios.load(write(tmp_path, text))


def test_unknown_scenario_names_list_the_available_ones():
    with pytest.raises(ScenarioError, match="available: forward"):
        scenarios.load("moonwalk")


def test_every_shipped_scenario_is_found_through_the_package():
    names = scenarios.available()
    assert names == [
        "forward",
        "push",
        "sidewalk",
        "stand",
        "stop_and_go",
        "terrain_slope_down",
        "terrain_slope_up",
        "terrain_soft",
        "terrain_step_down",
        "terrain_step_up",
        "turn",
    ]
    package = Path(str(files("sim.scenario"))).resolve()
    for name in names:
        path = scenarios.library_path(name)
        assert path.is_file() and path.resolve().is_relative_to(package)
        assert scenarios.load(name).name == name


def test_library_path_of_an_unknown_name_lists_the_available_ones():
    with pytest.raises(ScenarioError, match="available: forward, push"):
        scenarios.library_path("moonwalk")


def test_a_user_toml_loads_from_any_directory(tmp_path, monkeypatch):
    (tmp_path / "mine.toml").write_text(scenarios.library_path("forward").read_text())
    monkeypatch.chdir(tmp_path)
    assert scenarios.load("mine.toml").name == "mine"


def test_a_missing_file_is_a_scenario_error(tmp_path):
    with pytest.raises(ScenarioError, match="does not exist"):
        scenarios.load(str(tmp_path / "nope.toml"))


def test_overrides_reach_the_generator_config(tmp_path):
    s = scenarios.load(
        write(tmp_path, GOOD + "[hull]\nwidth_max_m = 0.4\n[weights]\njerk = 1e-6\n")
    )
    assert s.config.hull.width_max_m == 0.4 and s.config.weights.jerk == 1e-6


def test_a_reversed_command_is_ramped_like_any_speed_up(tmp_path):
    s = scenarios.load(
        write(
            tmp_path,
            (
                "duration_s = 6.0\n[[command]]\nstart_s = 0.0\nend_s = 3.0\n"
                "velocity = [0.2, 0.0, 0.0]\n"
                "[[command]]\nstart_s = 3.0\nend_s = 6.0\nvelocity = [-0.1, 0.0, 0.0]\n"
            ),
        )
    )
    step = s.limits.linear_accel_m_s2 * s.config.period_s
    commands = np.array([s.limited_command(k)[0] for k in range(60)])
    assert np.max(np.abs(np.diff(commands[30:]))) <= step + 1e-12
    assert commands[-1] == pytest.approx(-0.1)


def test_the_steady_window_starts_two_steps_after_the_command(tmp_path):
    s = scenarios.load(
        write(
            tmp_path,
            (
                "duration_s = 8.0\n[[command]]\nstart_s = 3.0\nend_s = 7.0\n"
                "velocity = [0.2, 0.0, 0.0]\n"
            ),
        )
    )
    assert s.walking_from_s == 3.0 and s.walking_until_s == 7.0


def _command(velocity) -> str:
    return GOOD.replace("[0.1, 0.0, 0.0]", str(list(velocity)))


@pytest.mark.parametrize("velocity", [(0.1, -0.1, 0.3), (-0.1, 0.1, -0.3), (0.0, 0.1, 0.2)])
def test_turning_while_side_stepping_beyond_the_leak_limit_is_refused(tmp_path, velocity):
    # each axis is within its own limit: only the combination is refused
    with pytest.raises(ScenarioError, match="beyond what the gait does together") as caught:
        scenarios.load(write(tmp_path, _command(velocity)))
    assert "off its v_x" in str(caught.value) and "\n" not in str(caught.value)


def test_a_refused_combination_exits_2_with_one_line(tmp_path, capsys):
    from sim.cli.main import main

    assert main(["run", write(tmp_path, _command((0.1, -0.1, 0.3))), "--no-record"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "together" in err and "Traceback" not in err


@pytest.mark.parametrize("velocity", [(0.15, -0.1, 0.2), (0.15, 0.1, 0.2)])
def test_combined_commands_inside_the_limit_are_walked_within_15_percent(velocity):
    from sim import walk
    from sim.scenario import parse

    data = {
        "description": "turning while side-stepping",
        "duration_s": 6.0,
        "command": [{"start_s": 0.0, "end_s": 4.0, "velocity": list(velocity)}],
    }
    errors = walk(parse(data, name="combined"), model="lipm").summary["velocity_error_pct"]
    assert all(abs(e) < 15.0 for e in errors if e is not None), errors
