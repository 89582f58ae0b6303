"""One run of a sweep, from its spec to its row; plain Python, no Ray (a Ray task calls it).

The scenario is the shipped TOML (read from the installed package, or the content the
spec carries), edited as the spec says and validated by :func:`sim.scenario.parse`, so
a swept value is checked exactly as the same value in a scenario file would be.
Whatever happens to the run (it raises, falls, or runs past its time limit), the answer
is a row saying how it ended.
"""

import contextlib
import copy
import math
import os
import signal
import socket
import threading
import time
import tomllib

from sim import scenario as scenarios
from sim.planner.basis_choice import AXES, BasisChoice
from sim.runs.simulate import simulate, with_horizon
from sim.scenario import Scenario
from sim.sweep.keys import run_key
from sim.sweep.spec import SCENARIO_TABLES

#: Push defaults: mid single support of the third step, walking forward (as robustness).
PUSH_TIME_S = 2.75
PUSH_DURATION_S = 0.1
#: Push directions by name -> angle from +x in the ground plane [deg].
DIRECTIONS_DEG = {"forward": 0.0, "left": 90.0, "backward": 180.0, "right": 270.0}
_COMMAND_AXES = {"command.vx": 0, "command.vy": 1, "command.wz": 2}


def scenario_data(run: dict) -> dict:
    """The scenario's TOML content with the run's edits applied (not yet validated)."""
    if "scenario_toml" in run:
        data = copy.deepcopy(run["scenario_toml"])
    else:
        data = tomllib.loads(scenarios.library_path(run["scenario"]).read_text())
    for field, value in run.items():
        table, _, key = field.partition(".")
        if key and table in SCENARIO_TABLES:
            data.setdefault(table, {})[key] = value
        elif field in _COMMAND_AXES:
            for segment in data.get("command", []):
                segment["velocity"][_COMMAND_AXES[field]] = value
    if "duration_s" in run:
        data["duration_s"] = run["duration_s"]
    if any(field.startswith("push.") for field in run):
        data["push"] = [push_table(run)]
    return data


def push_table(run: dict) -> dict:
    """The run's one push as a scenario ``[[push]]`` table."""
    duration = run.get("push.duration_s", PUSH_DURATION_S)
    if "push.force_n" in run:
        force = list(run["push.force_n"])
    else:
        if "push.direction" not in run or "push.impulse_n_s" not in run:
            raise ValueError("a push needs push.force_n, or push.direction and push.impulse_n_s")
        direction = run["push.direction"]
        angle = DIRECTIONS_DEG.get(direction, direction)
        if isinstance(angle, str):
            raise ValueError(
                f"push.direction {direction!r}: choose from {', '.join(DIRECTIONS_DEG)} or "
                "give an angle in degrees"
            )
        magnitude = float(run["push.impulse_n_s"]) / float(duration)
        rad = math.radians(float(angle))
        force = [round(magnitude * math.cos(rad), 9), round(magnitude * math.sin(rad), 9), 0.0]
    return {"time_s": run.get("push.time_s", PUSH_TIME_S), "duration_s": duration, "force_n": force}


def basis_choice(run: dict) -> BasisChoice:
    """The run's basis (the defaults of :class:`BasisChoice` for what it does not set)."""
    default = BasisChoice()
    keep = default.haar_keep
    if "basis.haar_keep" in run:
        keep = tuple((axis, run["basis.haar_keep"]) for axis in AXES)
    axes = run.get("basis.axes", default.axes)
    return BasisChoice(
        run.get("basis", "pulse"),
        tuple(axes.split(",")) if isinstance(axes, str) else tuple(axes),
        run.get("basis.laguerre_a", default.laguerre_pole),
        run.get("basis.laguerre_n", default.laguerre_functions),
        keep,
    )


def build(run: dict) -> tuple[Scenario, BasisChoice]:
    """The validated scenario and the basis of a run spec."""
    scenario = scenarios.parse(
        scenario_data(run), name=run["scenario"], source=f"run {run_key(run)}"
    )
    if "horizon" in run:
        scenario = with_horizon(scenario, run["horizon"])
    return scenario, basis_choice(run)


class _Deadline:
    """Interrupts the run (as Ctrl-C would) once ``timeout_s`` has passed.

    The full-model loop ends an interrupted run cleanly and keeps what it logged, so a
    run over its limit still has its summary; ``expired`` tells it apart from a real
    Ctrl-C. Signals only reach the main thread; elsewhere the driver's own limit (it
    cancels the task) is the only one.
    """

    def __init__(self, timeout_s: float | None) -> None:
        self.timeout_s = timeout_s
        self.expired = False

    def _alarm(self, signum, frame) -> None:
        self.expired = True
        raise KeyboardInterrupt

    @contextlib.contextmanager
    def armed(self):
        usable = self.timeout_s and threading.current_thread() is threading.main_thread()
        if not usable:
            yield
            return
        previous = signal.signal(signal.SIGALRM, self._alarm)
        signal.setitimer(signal.ITIMER_REAL, self.timeout_s)
        try:
            yield
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0.0)
            signal.signal(signal.SIGALRM, previous)


def execute(run: dict, timeout_s: float | None = None) -> dict:
    """Run one spec; its row: key, end, fell, error, run_wall_s, worker, summary.

    Args:
        run: the run's full spec (field -> value).
        timeout_s: the run's time limit [s] (None: none).

    Returns:
        ``end`` is the run's own (``completed``, ``fell``, ``error: ...``), or ``timeout``,
        or ``error`` when it raised before or after simulating (``error`` says what);
        ``summary`` is the summary JSON object, None when there is none.
    """
    row = {
        "key": run_key(run),
        "end": "error",
        "fell": None,
        "error": "",
        "summary": None,
        "worker": f"{socket.gethostname()}:{os.getpid()}",
    }
    start = time.perf_counter()
    deadline = _Deadline(timeout_s)
    try:
        with deadline.armed():
            scenario, basis = build(run)
            result = simulate(
                scenario,
                basis,
                run.get("model", "full"),
                stabiliser=run.get("stabiliser", True),
                seed=run.get("seed", 0),
            )
        summary = result.summary
        row.update(end=summary["end"], fell=summary["fell"], summary=summary)
        if summary["end"].startswith("error"):
            row["error"] = summary["end"][len("error: ") :]
        if deadline.expired:
            row.update(end="timeout", error=f"over the {timeout_s:g} s limit")
    except KeyboardInterrupt:
        if not deadline.expired:
            raise
        row.update(end="timeout", error=f"over the {timeout_s:g} s limit")
    except Exception as error:  # noqa: BLE001 - a failed run is a row, the sweep goes on
        row["error"] = f"{type(error).__name__}: {error}"
    row["run_wall_s"] = time.perf_counter() - start
    return row
