"""CoP (eq. 10) and foot-hull (eq. 11) rows: the rotated form against R(θ)ᵀ written out."""

import numpy as np
import pytest

from sim.planner.constraints import (
    FootHull,
    StateColumns,
    SupportPolygon,
    cop_rows,
    foot_rows,
)
from sim.planner.rotated_rows import RotatedRows
from sim.planner.steps import LEFT, RIGHT, GaitTiming, SupportSchedule

N_X, N_Y = 5, 4


def rotation(yaw):
    return np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])


def rows_of(k: int):
    """The rows of layout k of a 6-step walk, with random CoP maps; and their inputs."""
    rng = np.random.default_rng(k)
    schedule = SupportSchedule(GaitTiming(), n_steps=6, period_s=0.1, horizon=16)
    layout = schedule.layout(k)
    n_fixed = len(layout.fixed_positions)
    columns = StateColumns(n=6 + 2 * n_fixed, fixed_start=6)
    weights = layout.weights
    cop_x, cop_y = rng.normal(size=(16, N_X)), rng.normal(size=(16, N_Y))
    cop_state = rng.normal(size=(16, 3))
    cop = cop_rows(weights, layout.free, cop_x, cop_y, cop_state, SupportPolygon(), columns)
    last = schedule.n_footholds - 1
    feet = foot_rows(layout, schedule.sides, N_X + N_Y, FootHull(), last, columns)
    return layout, RotatedRows([cop, feet]), (cop_x, cop_y, cop_state), (cop, feet)


def values(rows: RotatedRows, blocks, z):
    """C z + offset of every row (lo <= value <= hi)."""
    lo = np.concatenate([b.lower for b in blocks])
    return rows.c @ z + (lo - rows.lower)


def step_after_a_fixed_foothold(layout, rows: RotatedRows, blocks, stance):
    """The first free step whose stance foothold is fixed, with that stance at ``stance``.

    Returns (j, known, n_cop, r): the step's index among the free footholds, the known
    vector with the stance's position in it, the number of CoP rows, and the step's rows.
    """
    position = {int(i): c for c, i in enumerate(layout.footholds)}
    j, c = next(
        (j, c)
        for j, c in enumerate(layout.free_positions)
        if not layout.free[position[int(layout.predecessor[c])]]
    )
    p = position[int(layout.predecessor[c])]
    known = np.zeros(rows.offset_map.shape[1])
    fixed_j = int(np.flatnonzero(np.flatnonzero(~layout.free) == p)[0])
    known[6 + 2 * fixed_j : 8 + 2 * fixed_j] = stance
    n_cop = blocks[0].x.shape[0]
    return j, known, n_cop, slice(n_cop + 2 * j, n_cop + 2 * j + 2)


@pytest.mark.parametrize("k", [0, 7, 10, 12])
def test_rows_are_the_local_frame_cop_and_step_for_any_yaws(k):
    layout, rows, (cop_x, cop_y, cop_state), blocks = rows_of(k)
    rng = np.random.default_rng(100 + k)
    m = len(layout.free_positions)
    assert m, "the layout must have free footholds"
    com = rng.normal(size=(3, 2))
    feet = rng.normal(size=(len(layout.footholds), 2))  # involved footholds' xy
    coefficients = rng.normal(size=N_X + N_Y)
    free, fixed = layout.free, ~layout.free
    z = np.concatenate([coefficients, feet[free, 0], feet[free, 1]])
    known = np.concatenate([com.ravel(), feet[fixed].ravel()])
    for yaw in (np.zeros(len(layout.footholds)), rng.uniform(-1, 1, len(layout.footholds))):
        rows.update(yaw, rows.offset_map @ known)
        got = values(rows, blocks, z)
        # eq. (10): the CoP in the frame of the box it stands on
        cop = np.column_stack(
            [cop_state @ com[:, 0] + cop_x @ coefficients[:N_X],
             cop_state @ com[:, 1] + cop_y @ coefficients[N_X:]]
        )  # fmt: skip
        centre = layout.weights @ feet
        box_yaw = layout.weights @ yaw
        local = np.array([rotation(a).T @ d for a, d in zip(box_yaw, cop - centre, strict=True)])
        n = len(box_yaw)
        assert np.allclose(got[:n], local[:, 0]) and np.allclose(got[n : 2 * n], local[:, 1])
        # eq. (11): each free foothold in the frame of its stance foot
        position = {int(i): c for c, i in enumerate(layout.footholds)}
        for j, c in enumerate(layout.free_positions):
            p = position[int(layout.predecessor[c])]
            step = rotation(yaw[p]).T @ (feet[c] - feet[p])
            assert np.allclose(got[2 * n + 2 * j : 2 * n + 2 * j + 2], step)


def test_rows_start_rotated_for_zero_yaw_and_come_back_to_it():
    layout, rows, _, blocks = rows_of(10)
    at_start = rows.c.copy()
    assert np.array_equal(at_start, np.vstack([b.x for b in blocks]))
    zeros = np.zeros(len(layout.footholds))
    offsets = np.zeros(rows.offset_map.shape[0])
    rows.update(np.full(len(layout.footholds), 0.3), offsets)
    assert not np.allclose(rows.c, at_start)
    rows.update(zeros, offsets)
    assert np.allclose(rows.c, at_start, atol=1e-15)


def test_a_held_foothold_is_pinned_in_its_stance_frame_and_clipped_to_the_hull():
    layout, rows, _, blocks = rows_of(10)
    stance = np.array([0.3, -0.1])
    j, known, n_cop, r = step_after_a_fixed_foothold(layout, rows, blocks, stance)
    yaw = np.full(len(layout.footholds), 0.4)
    rows.update(yaw, rows.offset_map @ known)
    lateral = 0.25 if blocks[1].lower[2 * j + 1] > 0 else -0.25  # a left or a right foot
    m = len(layout.free_positions)
    for local, held in (((0.1, lateral), (0.1, lateral)), ((0.9, lateral), (0.22, lateral))):
        rows.update(yaw, rows.offset_map @ known)
        rows.hold(n_cop + 2 * j, stance, stance + rotation(0.4) @ local)
        assert np.array_equal(rows.lower[r], rows.upper[r])
        # the foothold where it is held (0.9 m forward is beyond the hull: 0.22 m) meets them
        z = np.zeros(rows.c.shape[1])
        z[N_X + N_Y + j], z[N_X + N_Y + m + j] = stance + rotation(0.4) @ held
        assert np.allclose(rows.c[r] @ z, rows.lower[r])


def rectangle(centre, yaw, length_m=0.208, width_m=0.124):
    """The 4 corners of a sole rectangle centred on ``centre`` and turned by ``yaw``."""
    half = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * (length_m / 2, width_m / 2)
    return half @ rotation(yaw).T + np.asarray(centre, dtype=float)


def rectangle_gap_m(p, q):
    """Distance between two convex polygons (corners in order); negative if they overlap."""

    def axes(poly):
        edges = np.roll(poly, -1, axis=0) - poly
        return np.column_stack([-edges[:, 1], edges[:, 0]]) / np.linalg.norm(edges, axis=1)[:, None]

    separation = max(
        max((q @ n).min() - (p @ n).max(), (p @ n).min() - (q @ n).max())
        for n in np.vstack([axes(p), axes(q)])
    )
    if separation <= 0:
        return separation  # they overlap (or touch)

    def point_to_edges(point, poly):
        a, b = poly, np.roll(poly, -1, axis=0)
        s = np.clip(np.einsum("ij,ij->i", point - a, b - a) / np.sum((b - a) ** 2, axis=1), 0, 1)
        return np.min(np.linalg.norm(a + s[:, None] * (b - a) - point, axis=1))

    return min(min(point_to_edges(v, q) for v in p), min(point_to_edges(v, p) for v in q))


def test_at_the_inner_width_turned_soles_keep_the_parallel_gap_at_any_forward_offset():
    hull = FootHull()
    parallel_gap = hull.width_min_m - hull.sole_width_m
    for turn in np.linspace(-hull.max_step_yaw_rad, hull.max_step_yaw_rad, 17):
        for forward in np.linspace(hull.forward_min_m, hull.forward_max_m, 15):
            for side in (1.0, -1.0):  # a left foot beside a right stance foot, and its mirror
                landing = rectangle((forward, side * hull.inner_width_m(turn)), turn)
                gap = rectangle_gap_m(rectangle((0.0, 0.0), 0.0), landing)
                assert gap >= parallel_gap - 1e-9 and gap >= 0.01, (turn, forward, gap)
    # the bound grows with the turn; straight, it is width_min_m
    assert hull.inner_width_m(0.0) == pytest.approx(hull.width_min_m)
    assert hull.inner_width_m(0.4) > hull.inner_width_m(0.2) > hull.width_min_m


def test_rows_widen_the_inner_bound_with_the_relative_yaw_and_the_hold_obeys_it():
    schedule = SupportSchedule(GaitTiming(), n_steps=6, period_s=0.1, horizon=16)
    layout = schedule.layout(10)
    columns = StateColumns(n=6 + 2 * len(layout.fixed_positions), fixed_start=6)
    hull = FootHull()
    feet = foot_rows(layout, schedule.sides, N_X + N_Y, hull, schedule.n_footholds - 1, columns)
    rows = RotatedRows([feet], inner_width=hull.inner_width_m)
    yaw = np.zeros(len(layout.footholds))
    known = np.zeros(columns.n)
    rows.update(yaw, rows.offset_map @ known)
    straight_lo, straight_hi = rows.lower.copy(), rows.upper.copy()
    yaw[:] = 0.3 * np.arange(len(layout.footholds))  # each foothold turned 0.3 rad from the last
    rows.update(yaw, rows.offset_map @ known)
    widened = hull.inner_width_m(0.3) - hull.width_min_m
    checked = 0
    for j, i in enumerate(layout.footholds[layout.free_positions]):
        across = 2 * j + 1
        if i == schedule.n_footholds - 1:
            continue  # the closing step: its own bounds
        if schedule.sides[i] == 0:  # left: the lower bound is the inner one
            assert rows.lower[across] == pytest.approx(straight_lo[across] + widened)
            assert rows.upper[across] == straight_hi[across]
        else:
            assert rows.upper[across] == pytest.approx(straight_hi[across] - widened)
            assert rows.lower[across] == straight_lo[across]
        checked += 1
    assert checked >= 2


@pytest.mark.parametrize(
    "velocity", [(0.0, 0.0, 0.5), (0.0, 0.0, -0.5), (0.15, -0.1, 0.2), (-0.15, 0.1, -0.2)]
)
def test_planned_footholds_keep_the_soles_a_centimetre_apart_turning_at_the_limit(velocity):
    from sim import walk
    from sim.scenario import parse

    scenario = parse(
        {
            "description": "turning",
            "duration_s": 5.0,
            "command": [{"start_s": 0.0, "end_s": 4.0, "velocity": list(velocity)}],
        },
        name="turning",
    )
    footsteps = walk(scenario, model="lipm").trajectory["footsteps"]  # t, x, y, yaw
    turns = []
    for before, after in zip(footsteps[:-1], footsteps[1:], strict=True):
        gap = rectangle_gap_m(rectangle(before[1:3], before[3]), rectangle(after[1:3], after[3]))
        assert gap >= 0.01, (after[0], gap)
        turns.append(abs(after[3] - before[3]))
    if velocity[:2] == (0.0, 0.0):
        assert max(turns) == pytest.approx(FootHull().max_step_yaw_rad, abs=1e-6)


def test_a_hold_in_a_wider_hull_goes_further_out_but_never_closer_to_the_stance_foot():
    layout, rows, _, blocks = rows_of(10)
    stance = np.array([0.3, -0.1])
    j, known, n_cop, r = step_after_a_fixed_foothold(layout, rows, blocks, stance)
    yaw = np.zeros(len(layout.footholds))
    left = blocks[1].lower[2 * j + 1] > 0
    side = 1.0 if left else -1.0
    hull = FootHull()
    wider = FootHull(forward_max_m=0.35, forward_min_m=-0.3, width_max_m=0.55)
    bounds = wider.bounds(LEFT if left else RIGHT, closing=False)
    m = len(layout.free_positions)
    for local, held in (
        ((0.9, side * 0.9), (0.35, side * 0.55)),  # beyond both: the wider hull's corner
        ((-0.9, 0.0), (-0.3, side * hull.width_min_m)),  # across the stance: the gap kept
    ):
        rows.update(yaw, rows.offset_map @ known)
        rows.hold(n_cop + 2 * j, stance, stance + np.array(local), bounds)
        z = np.zeros(rows.c.shape[1])
        z[N_X + N_Y + j], z[N_X + N_Y + m + j] = stance + np.array(held)
        assert np.allclose(rows.c[r] @ z, rows.lower[r])
        assert np.array_equal(rows.lower[r], rows.upper[r])
