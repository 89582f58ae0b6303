"""A scenario's ``[[terrain]]`` tables, validated into :class:`~sim.world.terrain.TerrainPiece`.

::

    [[terrain]]
    kind = "step"        # the ground beyond start_m is height_m higher (negative: lower)
    start_m = 0.45       # along the path from the world origin [m]
    height_m = 0.02
    direction_deg = 0.0  # optional: the path's direction, world frame (default +x)

    [[terrain]]
    kind = "slope"       # over length_m the ground rises at angle_deg (negative: falls)
    start_m = 0.45
    length_m = 1.0
    angle_deg = 5.0

    [[terrain]]
    kind = "soft"        # over length_m the ground is soft
    start_m = 0.45
    length_m = 0.5
    timeconst_s = 0.1    # optional: contact spring time constant (floor: 0.02 s)
    dampratio = 1.0      # optional: contact damping ratio

Every problem is one :class:`ScenarioError` line saying what to change.
"""

import math

from sim.errors import ScenarioError
from sim.world.terrain import KINDS, TerrainPiece

#: the robot's feet stand within this distance of the origin: terrain starts beyond it [m]
MIN_START_M = 0.2
#: largest step up or down [m]
MAX_STEP_M = 0.1
#: steepest slope [deg]
MAX_SLOPE_DEG = 20.0
#: longest slope or soft patch [m] (the ground profile reaches 20 m)
MAX_LENGTH_M = 10.0
#: soft time constants allowed [s]: from the floor's own (0.02 s) to very soft
TIMECONST_RANGE_S = (0.02, 1.0)
_REQUIRED = {
    "step": {"kind", "start_m", "height_m"},
    "slope": {"kind", "start_m", "length_m", "angle_deg"},
    "soft": {"kind", "start_m", "length_m"},
}
_OPTIONAL = {
    "step": {"direction_deg"},
    "slope": {"direction_deg"},
    "soft": {"direction_deg", "timeconst_s", "dampratio"},
}


def parse_terrain(tables, source: str) -> tuple[TerrainPiece, ...]:
    """The ``[[terrain]]`` array of a scenario, validated, in the order along the path."""
    if not isinstance(tables, list) or not all(isinstance(t, dict) for t in tables):
        raise ScenarioError(f"{source}: terrain must be an array of tables ([[terrain]])")
    pieces = [_piece(table, f"{source}: terrain[{i}]") for i, table in enumerate(tables)]
    directions = {piece.direction_deg for piece in pieces}
    if len(directions) > 1:
        raise ScenarioError(
            f"{source}: [[terrain]] pieces lie along one path: give them all the same "
            f"direction_deg (got {sorted(directions)})"
        )
    ordered = sorted(pieces, key=lambda p: p.start_m)
    for first, second in zip(ordered, ordered[1:], strict=False):
        if second.start_m <= first.start_m or second.start_m < first.end_m - 1e-9:
            raise ScenarioError(
                f"{source}: [[terrain]] a {second.kind} at {second.start_m:g} m overlaps the "
                f"{first.kind} at {first.start_m:g}..{first.end_m:g} m; move one along the path"
            )
    return tuple(ordered)


def _piece(table: dict, label: str) -> TerrainPiece:
    kind = table.get("kind")
    if kind not in KINDS:
        raise ScenarioError(f"{label}: kind must be one of {', '.join(KINDS)}, got {kind!r}")
    missing = _REQUIRED[kind] - set(table)
    unknown = set(table) - _REQUIRED[kind] - _OPTIONAL[kind]
    if missing:
        raise ScenarioError(f"{label}: a {kind} needs {', '.join(sorted(missing))}")
    if unknown:
        allowed = sorted(_REQUIRED[kind] | _OPTIONAL[kind])
        raise ScenarioError(
            f"{label}: unknown key(s) {sorted(unknown)} for a {kind}; allowed: {allowed}"
        )
    values = {key: _number(table[key], f"{label}.{key}") for key in table if key != "kind"}
    if values["start_m"] < MIN_START_M:
        raise ScenarioError(
            f"{label}.start_m = {values['start_m']:g}: the robot stands within {MIN_START_M:g} m "
            "of the origin; start the terrain further along the path"
        )
    if kind == "step" and not 0.0 < abs(values["height_m"]) <= MAX_STEP_M:
        raise ScenarioError(
            f"{label}.height_m = {values['height_m']:g}: a step is up to {MAX_STEP_M:g} m up "
            "(positive) or down (negative), and not 0"
        )
    if kind in ("slope", "soft") and not 0.0 < values["length_m"] <= MAX_LENGTH_M:
        raise ScenarioError(
            f"{label}.length_m = {values['length_m']:g} must be in (0, {MAX_LENGTH_M:g}] m"
        )
    if kind == "slope" and not 0.0 < abs(values["angle_deg"]) <= MAX_SLOPE_DEG:
        raise ScenarioError(
            f"{label}.angle_deg = {values['angle_deg']:g}: a slope rises (positive) or falls "
            f"(negative) by up to {MAX_SLOPE_DEG:g} deg, and not 0"
        )
    low, high = TIMECONST_RANGE_S
    if kind == "soft" and not low <= values.get("timeconst_s", 0.1) <= high:
        raise ScenarioError(
            f"{label}.timeconst_s = {values['timeconst_s']:g} must be in [{low:g}, {high:g}] s "
            f"(the floor's is {low:g} s; larger is softer)"
        )
    if kind == "soft" and values.get("dampratio", 1.0) <= 0.0:
        raise ScenarioError(f"{label}.dampratio = {values['dampratio']:g} must be positive")
    return TerrainPiece(kind=kind, **values)


def _number(value, label: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ScenarioError(f"{label} must be a finite number, got {value!r}")
    return float(value)
