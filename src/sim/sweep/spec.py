"""A sweep file (TOML) read into the list of runs it asks for.

A sweep file looks like::

    description = "Laguerre pole a and number of functions N, forward and sideways."
    outputs = ["worst_zmp_margin_m"]   # optional: more summary keys, dotted paths
    timeout_s = 300                    # optional: per-run time limit [s] (default 600)

    [fixed]                 # fields every run has
    model = "full"
    basis = "laguerre"

    [grid]                  # every combination of these values
    scenario = ["forward", "sidewalk"]
    "basis.laguerre_a" = [0.2, 0.3, 0.5]
    "basis.laguerre_n" = [6, 10]

    [[case]]                # optional: named sets of fields, each crossed with the grid
    label = "heavier torso"
    "model.torso_mass_scale" = 1.1

    [random]                # optional: `draws` random draws, the same ones at every grid point
    draws = 5
    rng_seed = 0                        # seed of the draws
    "command.vx" = { uniform = [0.1, 0.3] }
    seed = { integers = [0, 1000] }     # also: { choice = [...] }

    [plot]                  # optional: the report's plot
    x = "basis.laguerre_a"
    y = ["velocity_error_abs_pct", "worst_zmp_margin_m"]

The fields a run may set (:data:`RUN_FIELDS`, and ``<table>.<field>`` for any field of
a scenario table) are checked here, so a typo stops the sweep before anything runs;
their values are checked by the run itself (a bad value is that run's error row).
"""

import dataclasses
import itertools
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.errors import BadInput
from sim.scenario.parse import TABLES

#: Fields of a run besides the scenario tables, and what they set.
RUN_FIELDS = {
    "scenario": "a shipped scenario's name, or a .toml path (read here, shipped as its content)",
    "model": "full (Talos in MuJoCo, the default) or lipm",
    "seed": "seed of the sensor noise (default 0)",
    "stabiliser": "close the balance loop (full model; default true)",
    "horizon": "N_p in samples of T",
    "duration_s": "simulated time [s]",
    "basis": "pulse, haar or laguerre",
    "basis.axes": 'channels that get the basis, e.g. ["x", "yaw"]',
    "basis.laguerre_a": "Laguerre pole a",
    "basis.laguerre_n": "number of Laguerre functions N",
    "basis.haar_keep": "Haar coefficients kept on every basis channel",
    "command.vx": "v_x of every command segment [m/s]",
    "command.vy": "v_y of every command segment [m/s]",
    "command.wz": "ω_z of every command segment [rad/s]",
    "push.time_s": "start of the one push (default 2.75 s: mid single support of step 3)",
    "push.duration_s": "length of the push (default 0.1 s)",
    "push.direction": "left, right, forward, backward, or an angle from +x in degrees",
    "push.impulse_n_s": "|F| times the duration [N s] (with push.direction)",
    "push.force_n": "[f_x, f_y, f_z] world frame [N] (instead of direction and impulse)",
}
#: Scenario tables a run may edit as ``<table>.<field>`` (see sim.scenario.parse).
SCENARIO_TABLES = TABLES
DEFAULT_TIMEOUT_S = 600.0
_TOP_KEYS = {"description", "outputs", "timeout_s", "fixed", "grid", "case", "random", "plot"}
_DISTRIBUTIONS = ("uniform", "integers", "choice")


@dataclass(frozen=True)
class PlotSpec:
    """What the report plots.

    Attributes:
        x: the swept field on the horizontal axis (None: the first numeric varied field).
        y: the row columns plotted, one panel each (None: a default set).
    """

    x: str | None = None
    y: tuple[str, ...] | None = None


@dataclass(frozen=True)
class Sweep:
    """A sweep: the runs it asks for and what to keep of them.

    Attributes:
        name: the file's stem.
        description: one line for humans.
        runs: every run's full spec (field -> value), in order; a run's key hashes it.
        varied: the fields that differ between runs (``case`` when there are cases, the
            grid's, then the random ones), in file order.
        outputs: summary keys (dotted paths) kept as columns besides the defaults.
        timeout_s: per-run time limit [s].
        plot: the report's plot.
    """

    name: str
    description: str
    runs: tuple[dict, ...]
    varied: tuple[str, ...]
    outputs: tuple[str, ...] = ()
    timeout_s: float = DEFAULT_TIMEOUT_S
    plot: PlotSpec = PlotSpec()


def load(path: str | Path) -> Sweep:
    """Read and expand a sweep file; a problem is a :class:`BadInput` saying what to change."""
    path = Path(path)
    if not path.is_file():
        raise BadInput(f"sweep file {str(path)!r} does not exist")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise BadInput(f"{path}: not valid TOML: {err}") from None
    return parse(data, name=path.stem, source=str(path), base_dir=path.parent)


def parse(data: dict, name: str, source: str = "<sweep>", base_dir: Path | None = None) -> Sweep:
    """Expand a sweep file's content into its runs.

    Args:
        data: the parsed TOML.
        name: the sweep's name.
        source: where it came from, for messages.
        base_dir: scenario paths are relative to it (default the working directory).
    """
    unknown = set(data) - _TOP_KEYS
    if unknown:
        raise BadInput(f"{source}: unknown key(s) {sorted(unknown)}; allowed: {sorted(_TOP_KEYS)}")
    fixed = _table(data, "fixed", source)
    grid = _table(data, "grid", source)
    random = dict(_table(data, "random", source))
    draws = random.pop("draws", None)
    draw_seed = random.pop("rng_seed", 0)
    if draws is None and not random:
        draws = 1
    elif draws is None or isinstance(draws, bool) or not isinstance(draws, int):
        raise BadInput(f"{source}: [random] needs draws = <number of draws, an integer>")
    for field, values in grid.items():
        if not isinstance(values, list) or not values:
            raise BadInput(f"{source}: [grid] {field} must be a non-empty list of values")
    cases = _cases(data.get("case", []), source)
    case_fields = {field for case in cases for field in case} - {"case"}
    for field in [*fixed, *grid, *random, *case_fields]:
        _check_field(field, source)
    tables = [set(fixed), set(grid), set(random), case_fields]
    both = {f for i, a in enumerate(tables) for b in tables[i + 1 :] for f in a & b}
    if both:
        raise BadInput(f"{source}: field(s) {sorted(both)} set in more than one table")
    if "scenario" not in {*fixed, *grid, *random, *case_fields}:
        raise BadInput(f"{source}: no scenario; set it in [fixed] or [grid]")
    draw_rows = _draws(random, int(draws), int(draw_seed), source)
    runs = []
    for case in cases or [{}]:
        for values in itertools.product(*grid.values()):
            point = dict(zip(grid, values, strict=True))
            for drawn in draw_rows:
                run = {"model": "full", "seed": 0, **fixed, **case, **point, **drawn}
                runs.append(_ship_scenario_file(run, base_dir, source))
    outputs = data.get("outputs", [])
    if not isinstance(outputs, list) or not all(isinstance(o, str) for o in outputs):
        raise BadInput(f"{source}: outputs must be a list of summary keys (dotted paths)")
    timeout = data.get("timeout_s", DEFAULT_TIMEOUT_S)
    if isinstance(timeout, bool) or not isinstance(timeout, int | float) or timeout <= 0:
        raise BadInput(f"{source}: timeout_s must be a positive number of seconds")
    plot = _table(data, "plot", source)
    if set(plot) - {"x", "y"}:
        raise BadInput(f"{source}: [plot] takes x and y only")
    y = plot.get("y")
    return Sweep(
        name=name,
        description=str(data.get("description", "")),
        runs=tuple(runs),
        varied=tuple([*(["case"] if cases else []), *grid, *random]),
        outputs=tuple(outputs),
        timeout_s=float(timeout),
        plot=PlotSpec(plot.get("x"), tuple(y) if y is not None else None),
    )


def _table(data: dict, key: str, source: str) -> dict:
    """The table ``[key]``, its dotted keys flattened back to field names.

    Unquoted, ``basis.laguerre_a = 0.3`` is TOML for ``basis = {laguerre_a = 0.3}``; both
    spellings mean the field ``basis.laguerre_a``. A distribution (``{uniform = [...]}``)
    is a value, not a nested field.
    """
    table = data.get(key, {})
    if not isinstance(table, dict):
        raise BadInput(f"{source}: {key} must be a table ([{key}])")
    return _flatten(table) if key in ("fixed", "grid", "random") else table


def _flatten(table: dict, prefix: str = "") -> dict:
    flat = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        is_law = isinstance(value, dict) and len(value) == 1 and next(iter(value)) in _DISTRIBUTIONS
        if isinstance(value, dict) and not is_law:
            flat.update(_flatten(value, f"{name}."))
        else:
            flat[name] = value
    return flat


def _cases(cases, source: str) -> list[dict]:
    """The ``[[case]]`` tables, each with its ``label`` as the field ``case``."""
    if not isinstance(cases, list) or not all(isinstance(c, dict) for c in cases):
        raise BadInput(f"{source}: case must be an array of tables ([[case]])")
    out = []
    for i, case in enumerate(cases):
        fields = _flatten(case)
        label = fields.pop("label", None)
        if not isinstance(label, str) or not label:
            raise BadInput(f'{source}: case[{i}] needs label = "<its name>"')
        out.append({"case": label, **fields})
    labels = [c["case"] for c in out]
    if len(set(labels)) != len(labels):
        raise BadInput(f"{source}: two [[case]] tables have the same label")
    return out


def _check_field(field: str, source: str) -> None:
    """A field a run may set, else a BadInput listing what is allowed."""
    if field in RUN_FIELDS:
        return
    table, _, name = field.partition(".")
    if table in SCENARIO_TABLES:
        names = [f.name for f in dataclasses.fields(SCENARIO_TABLES[table])]
        if name in names:
            return
        raise BadInput(f"{source}: unknown field {field!r}; [{table}] has {', '.join(names)}")
    raise BadInput(
        f"{source}: unknown field {field!r}; allowed: {', '.join(RUN_FIELDS)}, or "
        f"<table>.<field> for a scenario table ({', '.join(SCENARIO_TABLES)})"
    )


def _draws(random: dict, draws: int, seed: int, source: str) -> list[dict]:
    """``draws`` random rows of the [random] fields (one row of nothing without them)."""
    if draws < 1:
        raise BadInput(f"{source}: [random] draws must be at least 1")
    rng = np.random.default_rng(seed)
    columns = {}
    for field, law in random.items():
        if not (isinstance(law, dict) and len(law) == 1 and next(iter(law)) in _DISTRIBUTIONS):
            raise BadInput(
                f"{source}: [random] {field} must be one of "
                + ", ".join(f"{{ {d} = [...] }}" for d in _DISTRIBUTIONS)
            )
        kind, args = next(iter(law.items()))
        if not isinstance(args, list) or not args or (kind != "choice" and len(args) != 2):
            raise BadInput(f"{source}: [random] {field}: {kind} needs [low, high]")
        if kind == "uniform":
            columns[field] = [float(v) for v in rng.uniform(args[0], args[1], draws)]
        elif kind == "integers":  # both ends included
            columns[field] = [int(v) for v in rng.integers(args[0], args[1] + 1, draws)]
        else:
            columns[field] = [args[int(i)] for i in rng.integers(0, len(args), draws)]
    for field, values in columns.items():
        if any(isinstance(v, float) and not math.isfinite(v) for v in values):
            raise BadInput(f"{source}: [random] {field} drew a non-finite value")
    return [{f: columns[f][i] for f in columns} for i in range(draws)]


def _ship_scenario_file(run: dict, base_dir: Path | None, source: str) -> dict:
    """A scenario given as a path is read here and travels in the run as its content.

    Workers then need nothing from the submitting checkout, and the run's key changes
    when the file does.
    """
    scenario = run["scenario"]
    if not isinstance(scenario, str):
        raise BadInput(f"{source}: scenario must be a name or a .toml path, got {scenario!r}")
    if not scenario.endswith(".toml"):
        return run
    path = (base_dir or Path.cwd()) / scenario
    try:
        content = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise BadInput(f"{source}: scenario {scenario!r}: {err}") from None
    return {**run, "scenario": Path(scenario).stem, "scenario_toml": content}
