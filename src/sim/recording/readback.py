"""An ``.rrd`` recording read back, and its summary for a terminal.

rerun-sdk 0.41 has no ``rerun.dataframe``; the chunk reader suffices:
``rerun.chunk.RrdReader(path).stream()`` yields :class:`rerun.chunk.Chunk` objects, and
``Chunk.to_record_batch()`` gives a pyarrow batch with one column per timeline
(``duration[ns]`` for ours) and one list column per component (``Scalars:scalars``).
No index, catalog or datafusion needed.
"""

import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute  # noqa: F401  (pa.compute)

from sim.errors import BadInput
from sim.recording import paths as p

SCALARS = "Scalars:scalars"
SERIES_NAMES = "SeriesLines:names"
TEXT = "TextDocument:text"
#: The timeline a series on several is read on: the per-solve entities are on both.
PREFERRED = (p.MPC_TIME, p.SIM_TIME)


@dataclass
class RecordingContents:
    """What a recording holds (the data store, not its blueprint).

    Attributes:
        application_id: the rerun application id.
        entity_paths: every entity with data, sorted.
        time_ranges_s: per timeline, (first, last) time [s].
        series: per Scalars entity, (times [s], values (n, m)) on its timeline, time-sorted;
            an entity on several timelines is read on the first of :data:`PREFERRED`.
        timelines: per entity with temporal data, the timelines its rows are on, sorted.
        rows: per entity with temporal data, its number of rows (ticks, solves).
        series_names: per Scalars entity, the names of its m columns (its SeriesLines).
        texts: per static TextDocument entity, its text.
    """

    application_id: str
    entity_paths: tuple[str, ...]
    time_ranges_s: dict[str, tuple[float, float]]
    series: dict[str, tuple[np.ndarray, np.ndarray]] = field(repr=False)
    series_names: dict[str, list[str]] = field(repr=False)
    texts: dict[str, str] = field(repr=False)
    timelines: dict[str, tuple[str, ...]] = field(repr=False, default_factory=dict)
    rows: dict[str, int] = field(repr=False, default_factory=dict)

    def scalars(self, entity: str, column: int | str = 0) -> np.ndarray:
        """One column of the Scalars at ``entity``, by index or by series name.

        Args:
            entity: the entity path, with or without a leading ``/``.
            column: the column's index, or its name (e.g. ``"com x measured [m]"``).
        """
        key = "/" + entity.lstrip("/")
        if key not in self.series:
            raise KeyError(f"no Scalars series at {key}")
        if isinstance(column, str):
            column = self.series_names.get(key, []).index(column)
        return self.series[key][1][:, column]

    def times_s(self, entity: str) -> np.ndarray:
        """Times of the Scalars at ``entity`` on its (preferred) timeline [s]."""
        return self.series["/" + entity.lstrip("/")][0]


def read_recording(path: Path) -> RecordingContents:
    """Read a recording back.

    Raises:
        BadInput: the file is missing, not ``.rrd``, corrupt or holds no recording.
    """
    path = Path(path)
    if path.suffix != ".rrd":
        raise BadInput(f"{str(path)!r} is not a rerun recording: expected a .rrd file")
    if not path.is_file():
        raise BadInput(f"recording {str(path)!r} not found")
    from rerun.chunk import RrdReader

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a file without footer is read by a full scan
            reader = RrdReader(path)
            stores = reader.recordings()
            if not stores:
                raise BadInput(f"{str(path)!r} holds no rerun recording (only a blueprint?)")
            chunks = list(reader.stream(store=stores[0]))
    except BadInput:
        raise
    except (RuntimeError, ValueError, OSError) as err:
        raise BadInput(f"{str(path)!r} is not a readable rerun recording: {err}") from None
    return _contents(stores[0].application_id, chunks)


def _contents(application_id: str, chunks) -> RecordingContents:
    entities: set[str] = set()
    ranges: dict[str, list[float]] = {}
    parts: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    texts: dict[str, str] = {}
    names: dict[str, list[str]] = {}
    on_timelines: dict[str, set[str]] = {}
    rows: dict[str, int] = {}
    for chunk in chunks:
        entity = chunk.entity_path
        if entity.startswith("/__") or chunk.is_empty:
            continue
        entities.add(entity)
        batch = chunk.to_record_batch()
        columns = batch.schema.names
        times = {}
        for timeline in chunk.timeline_names:
            seconds = _seconds(batch.column(timeline))
            times[timeline] = seconds
            lo, hi = ranges.setdefault(timeline, [np.inf, -np.inf])
            ranges[timeline] = [min(lo, float(seconds.min())), max(hi, float(seconds.max()))]
        timeline = _series_timeline(times)
        if SCALARS in columns and timeline is not None:
            values = _rows(batch.column(SCALARS))
            if values is not None:
                parts.setdefault(entity, []).append((times[timeline], values))
        if times:
            on_timelines.setdefault(entity, set()).update(times)
            rows[entity] = rows.get(entity, 0) + batch.num_rows
        if SERIES_NAMES in columns and chunk.is_static:
            names[entity] = batch.column(SERIES_NAMES)[-1].as_py()
        if TEXT in columns and chunk.is_static:
            texts[entity] = batch.column(TEXT).flatten()[-1].as_py()
    series = {}
    for entity, pieces in parts.items():
        t = np.concatenate([piece[0] for piece in pieces])
        v = np.concatenate([piece[1] for piece in pieces])
        order = np.argsort(t, kind="stable")
        series[entity] = (t[order], v[order])
    return RecordingContents(
        application_id=application_id,
        entity_paths=tuple(sorted(entities)),
        time_ranges_s={k: (lo, hi) for k, (lo, hi) in sorted(ranges.items())},
        series=series,
        series_names=names,
        texts=texts,
        timelines={k: tuple(sorted(v)) for k, v in on_timelines.items()},
        rows=rows,
    )


def _series_timeline(times: dict[str, np.ndarray]) -> str | None:
    """The timeline a chunk's series is read on: its only one, else the preferred one."""
    if len(times) == 1:
        return next(iter(times))
    return next((name for name in PREFERRED if name in times), None)


def _seconds(column: pa.Array) -> np.ndarray:
    if pa.types.is_duration(column.type) or pa.types.is_timestamp(column.type):
        unit = column.type.unit
        scale = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}[unit]
        return column.cast(pa.int64()).to_numpy(zero_copy_only=False) * scale
    return column.to_numpy(zero_copy_only=False).astype(float)  # a sequence timeline


def _rows(column: pa.Array) -> np.ndarray | None:
    """A list column with the same number m of floats in every row, as (n, m)."""
    lengths = pa.compute.list_value_length(column).to_numpy(zero_copy_only=False)
    if len(lengths) == 0 or np.any(lengths != lengths[0]) or lengths[0] == 0:
        return None
    values = column.flatten().to_numpy(zero_copy_only=False).astype(float)
    return values.reshape(len(column), int(lengths[0]))


def _stats_ms(values: np.ndarray) -> str:
    return (
        f"median {np.median(values):.3f} / p90 {np.percentile(values, 90):.3f} / "
        f"max {values.max():.3f} ms"
    )


#: What replay says of a recording without its end marker.
INCOMPLETE = "no end marker (the file was cut short while it was written, or copied in part)"


def run_end(contents: RecordingContents) -> str | None:
    """How the recorded run ended (``completed after 6.000 s simulated``), None if unknown.

    The end is the last entry a recording gets (:data:`sim.recording.paths.RUN_END`), so a
    recording without it is incomplete.
    """
    return contents.texts.get("/" + p.RUN_END)


def summary_lines(path: Path, contents: RecordingContents) -> list[str]:
    """A terminal summary: how the run ended, timelines, entities, MPC solves and their times."""
    lines = [f"{path} (application {contents.application_id!r})"]
    title = contents.texts.get("/" + p.RUN_INFO, "").splitlines()
    if title:
        lines.append("  run: " + title[0].lstrip("# "))
    end = run_end(contents)
    if end is None:
        end = f"unknown; incomplete: {INCOMPLETE}"
    lines.append(f"  end: {end}")
    for timeline, (lo, hi) in contents.time_ranges_s.items():
        lines.append(f"  timeline {timeline}: {lo:.3f} .. {hi:.3f} s ({hi - lo:.3f} s)")
    if "/" + p.SOLVE_MS not in contents.series:
        lines.append("  MPC: no solves recorded")
    else:
        cycle = contents.scalars(p.SOLVE_MS, 0)  # cycle (build + solve)
        feasible = contents.series.get("/" + p.FEASIBLE)
        bad = 0 if feasible is None else int(np.sum(feasible[1] < 0.5))
        lines.append(f"  MPC: {len(cycle)} solves, {bad} infeasible")
        lines.append(f"    cycle (build + solve): {_stats_ms(cycle)}")
        lines.append(f"    solver only:           {_stats_ms(contents.scalars(p.SOLVE_MS, 1))}")
    bases = contents.texts.get("/" + p.BASES)
    if bases:
        lines.append(
            "  bases: " + "; ".join(ln[2:] for ln in bases.splitlines() if ln.startswith("- "))
        )
    lines.append(f"  {len(contents.entity_paths)} entities:")
    lines.extend(f"    {entity}" for entity in contents.entity_paths)
    return lines
