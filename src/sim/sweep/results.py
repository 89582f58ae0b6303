"""The results file: one CSV row a run, appended (and flushed to disk) as each run ends.

Columns: the run's key and index, the swept fields, how it ended, the default and the
requested outputs (summary keys, dotted paths: ``mpc.solve_ms.median``,
``velocity_error_pct.0``), where and how long it ran, the run's full spec and its whole
summary as JSON, so nothing a run returned is lost. Every record is one line (newlines in
messages are replaced), so a file cut short by a kill is repaired by dropping its
unfinished last line. Cells are JSON (numbers, true/false, lists) or plain text; an
empty cell is None.
"""

import csv
import json
import math
import os
from pathlib import Path

from sim.errors import BadInput
from sim.sweep.keys import canonical
from sim.sweep.spec import Sweep

#: Summary keys every results file has, after the swept fields.
DEFAULT_OUTPUTS = (
    "sim_time_s",
    "fell_at_s",
    "velocity_error_pct.0",
    "velocity_error_pct.1",
    "velocity_error_pct.2",
    "velocity_error_abs_pct",
    "worst_zmp_margin_m",
    "max_tilt_deg",
    "mpc.solve_ms.median",
    "mpc.solve_ms.p90",
    "mpc.infeasible",
    "wall_time_s",
)
_HEAD = ("key", "index")
_END = ("end", "fell", "error")
_TAIL = ("run_wall_s", "worker", "spec", "summary")


def columns(sweep: Sweep) -> list[str]:
    """The results file's header for ``sweep``."""
    outputs = [o for o in sweep.outputs if o not in DEFAULT_OUTPUTS]
    return [*_HEAD, *sweep.varied, *_END, *DEFAULT_OUTPUTS, *outputs, *_TAIL]


def lookup(summary: dict | None, path: str):
    """The summary value at a dotted path (list items by index); None if absent."""
    if summary is None:
        return None
    if path == "velocity_error_abs_pct":
        errors = [abs(e) for e in summary.get("velocity_error_pct", []) if e is not None]
        return max(errors) if errors else None
    value = summary
    for part in path.split("."):
        if isinstance(value, dict) and part in value:
            value = value[part]
        elif isinstance(value, list) and part.isdigit() and int(part) < len(value):
            value = value[int(part)]
        else:
            return None
    return value


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, str):
        return value.replace("\r", " ").replace("\n", " | ")
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return json.dumps(value, separators=(",", ":"), allow_nan=True)


def parse_cell(text: str):
    """A cell back to its value: JSON where it is JSON, else the text; empty is None."""
    if text == "":
        return None
    try:
        return json.loads(text)
    except ValueError:
        return text


class ResultsFile:
    """The CSV file of a sweep: the rows already there, and appending new ones.

    Args:
        path: the file (created with its header if it does not exist).
        sweep: the sweep its rows belong to (its header must match the file's).
    """

    def __init__(self, path: str | Path, sweep: Sweep) -> None:
        self.path = Path(path)
        self.sweep = sweep
        self.columns = columns(sweep)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._repair()
        if not self.path.exists() or self.path.stat().st_size == 0:
            with self.path.open("w", newline="") as file:
                csv.writer(file).writerow(self.columns)
        header = self.rows_header()
        if header != self.columns:
            raise BadInput(
                f"{self.path} holds another sweep's columns ({len(header)} vs "
                f"{len(self.columns)}); give another --results file"
            )
        self._file = None

    def _repair(self) -> None:
        """Drop an unfinished last line (the writer was killed while writing it)."""
        if not self.path.exists():
            return
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):
            self.path.write_bytes(data[: data.rfind(b"\n") + 1])

    def rows_header(self) -> list[str]:
        """The file's header."""
        with self.path.open(newline="") as file:
            return next(csv.reader(file), [])

    def rows(self) -> list[dict]:
        """Every row in the file, its cells parsed back to values."""
        with self.path.open(newline="") as file:
            return [{k: parse_cell(v) for k, v in row.items()} for row in csv.DictReader(file)]

    def finished_keys(self) -> set[str]:
        """Keys of the runs that have a row (whatever their end): they are not run again."""
        return {str(row["key"]) for row in self.rows()}

    def append(self, row: dict, run: dict, index: int) -> None:
        """Write one run's row and push it to disk before returning."""
        if self._file is None:
            self._file = self.path.open("a", newline="")
        summary = row.get("summary")
        values = {
            "key": row["key"],
            "index": index,
            **{field: run.get(field) for field in self.sweep.varied},
            **{name: row.get(name) for name in (*_END, "run_wall_s", "worker")},
            "spec": canonical(run),
            "summary": json.dumps(summary, separators=(",", ":")) if summary else None,
        }
        for name in self.columns:
            if name not in values:
                values[name] = lookup(summary, name)
        csv.writer(self._file).writerow([_cell(values[name]) for name in self.columns])
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        """Close the file (rows are on disk already)."""
        if self._file is not None:
            self._file.close()
            self._file = None
