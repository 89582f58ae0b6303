"""Unknown ground: the [[terrain]] tables, and the MuJoCo ground they build."""

import math

import mujoco
import numpy as np
import pytest

from sim import scenario as scenarios
from sim.errors import ScenarioError
from sim.world.perturbations import ModelErrors, perturb_model
from sim.world.physics import Physics, PhysicsConfig
from sim.world.terrain import TerrainPiece, ground_height_m

WALK = {"duration_s": 2.0, "command": [{"start_s": 0.0, "end_s": 2.0, "velocity": [0.2, 0, 0]}]}


def parse(*terrain: dict):
    return scenarios.parse({**WALK, "terrain": list(terrain)}, name="t", source="t.toml")


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"kind": "hill", "start_m": 0.5}, "kind must be one of step, slope, soft"),
        ({"kind": "step", "start_m": 0.5}, "a step needs height_m"),
        ({"kind": "step", "start_m": 0.5, "height_m": 0.02, "angle_deg": 3}, "unknown key"),
        ({"kind": "step", "start_m": 0.1, "height_m": 0.02}, "the robot stands within 0.2 m"),
        ({"kind": "step", "start_m": 0.5, "height_m": 0.3}, "a step is up to 0.1 m"),
        ({"kind": "step", "start_m": 0.5, "height_m": "2 cm"}, "must be a finite number"),
        ({"kind": "slope", "start_m": 0.5, "length_m": 1.0, "angle_deg": 0.0}, "and not 0"),
        ({"kind": "slope", "start_m": 0.5, "length_m": -1.0, "angle_deg": 5}, "length_m"),
        ({"kind": "soft", "start_m": 0.5, "length_m": 0.5, "timeconst_s": 0.001}, "timeconst_s"),
        ({"kind": "soft", "start_m": 0.5, "length_m": 0.5, "dampratio": 0.0}, "dampratio"),
    ],
)
def test_a_bad_terrain_table_is_refused_with_what_to_change(table, message):
    with pytest.raises(ScenarioError, match=message) as error:
        parse(table)
    assert "\n" not in str(error.value)


def test_terrain_pieces_must_not_overlap_and_share_one_path():
    slope = {"kind": "slope", "start_m": 0.5, "length_m": 1.0, "angle_deg": 5.0}
    with pytest.raises(ScenarioError, match="overlaps"):
        parse(slope, {"kind": "step", "start_m": 1.0, "height_m": 0.02})
    with pytest.raises(ScenarioError, match="same direction_deg"):
        parse(slope, {"kind": "step", "start_m": 2.0, "height_m": 0.02, "direction_deg": 90.0})
    pieces = parse({"kind": "step", "start_m": 2.0, "height_m": -0.02}, slope).terrain
    assert [p.kind for p in pieces] == ["slope", "step"]  # in order along the path


def test_the_lipm_refuses_terrain():
    from sim.planner.basis_choice import BasisChoice
    from sim.runs.simulate import simulate

    with pytest.raises(ScenarioError, match="flat ground"):
        simulate(scenarios.load("terrain_step_up"), BasisChoice("pulse"), "lipm")


def height_at(model: mujoco.MjModel, x: float, y: float) -> tuple[float, str]:
    """The ground's top under (x, y): a ray cast down that sees geom group 0 only."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    geom = np.array([-1], dtype=np.int32)
    start = np.array([x, y, 0.5])
    groups = np.array([1, 0, 0, 0, 0, 0], dtype=np.uint8)  # group 0: the floor and terrain
    distance = mujoco.mj_ray(model, data, start, np.array([0.0, 0.0, -1.0]), groups, 1, -1, geom)
    return 0.5 - distance, model.geom(int(geom[0])).name


def test_a_step_is_a_ground_box_of_its_height_in_the_simulated_world():
    (piece,) = scenarios.load("terrain_step_up").terrain
    physics = Physics(config=PhysicsConfig(terrain=(piece,)))
    before, name_before = height_at(physics.model, 0.45, -0.3)
    after, name_after = height_at(physics.model, 0.55, 0.3)
    assert before == pytest.approx(0.0, abs=1e-9) and name_before.startswith("terrain_")
    assert after == pytest.approx(0.02, abs=1e-9) and name_after.startswith("terrain_")
    assert physics.model.geom("floor").pos[2] < -0.4  # the flat floor sank below the boxes
    assert height_at(Physics().model, 0.55, 0.3)[0] == pytest.approx(0.0, abs=1e-9)
    # the robot starts standing on the ground, as on the flat floor
    assert physics.sole_position("left")[2] == pytest.approx(0.0, abs=1e-3)


def test_a_sideways_step_down_a_slope_and_a_soft_patch_are_built_where_they_are_said():
    down = TerrainPiece("step", 0.4, direction_deg=90.0, height_m=-0.02)
    model = Physics(config=PhysicsConfig(terrain=(down,))).model
    assert height_at(model, 0.0, 0.5)[0] == pytest.approx(-0.02, abs=1e-9)
    assert height_at(model, 0.5, 0.0)[0] == pytest.approx(0.0, abs=1e-9)
    slope = TerrainPiece("slope", 0.4, length_m=1.0, angle_deg=5.0)
    soft = TerrainPiece("soft", 1.6, length_m=0.5, timeconst_s=0.2)
    model = Physics(config=PhysicsConfig(terrain=(slope, soft))).model
    rise = math.tan(math.radians(5.0))
    for x in (0.5, 0.9, 1.3):
        assert height_at(model, x, 0.2)[0] == pytest.approx((x - 0.4) * rise, abs=1e-9)
        assert ground_height_m((slope, soft), x) == pytest.approx((x - 0.4) * rise)
    top, name = height_at(model, 1.8, 0.0)
    assert top == pytest.approx(rise, abs=1e-9)
    assert model.geom(name).solref.tolist() == [0.2, 1.0]
    assert model.geom(name).priority > model.geom("floor").priority
    perturb_model(model, ModelErrors(friction=0.5))
    assert model.geom(name).friction[0] == 0.5  # less friction reaches the terrain too


def test_the_no_slip_solver_is_a_model_key_bounded_and_set_in_the_simulated_world():
    errors = scenarios.parse(
        {**WALK, "model": {"noslip_iterations": 10}}, name="t", source="t.toml"
    ).model_errors
    model = Physics().model
    assert model.opt.noslip_iterations == 0  # MuJoCo's soft contacts as they are
    perturb_model(model, errors)
    assert model.opt.noslip_iterations == 10
    with pytest.raises(ScenarioError, match="noslip_iterations = 101 must be in 0..100"):
        scenarios.parse({**WALK, "model": {"noslip_iterations": 101}}, name="t", source="t.toml")


def test_the_friction_cone_and_impratio_are_model_keys_checked_and_set_in_the_world():
    import mujoco

    errors = scenarios.parse(
        {**WALK, "model": {"friction_cone": "elliptic", "impratio": 10.0}}, name="t", source="t"
    ).model_errors
    model = Physics().model
    assert model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL and model.opt.impratio == 1.0
    perturb_model(model, errors)
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and model.opt.impratio == 10.0
    perturb_model(model, ModelErrors(friction_cone="pyramidal"))
    assert model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
    with pytest.raises(ScenarioError, match="friction_cone = 'round' must be one of"):
        scenarios.parse({**WALK, "model": {"friction_cone": "round"}}, name="t", source="t")
    with pytest.raises(ScenarioError, match="impratio = 0.5 must be in 1..1000"):
        scenarios.parse({**WALK, "model": {"impratio": 0.5}}, name="t", source="t")
