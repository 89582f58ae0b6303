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
    ],
)
def test_bad_scenarios_say_what_is_wrong(tmp_path, text, message):
    with pytest.raises(ScenarioError, match=message):
        scenarios.load(write(tmp_path, text))


def test_unknown_scenario_names_list_the_available_ones():
    with pytest.raises(ScenarioError, match="available: forward"):
        scenarios.load("moonwalk")


def test_a_missing_file_is_a_scenario_error(tmp_path):
    with pytest.raises(ScenarioError, match="does not exist"):
        scenarios.load(str(tmp_path / "nope.toml"))


def test_overrides_reach_the_generator_config(tmp_path):
    s = scenarios.load(
        write(tmp_path, GOOD + "[hull]\nwidth_max_m = 0.4\n[weights]\njerk = 1e-6\n")
    )
    assert s.config.hull.width_max_m == 0.4 and s.config.weights.jerk == 1e-6
