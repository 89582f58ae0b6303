"""The sweep's runs as Ray tasks: submitted a few at a time, each row written as it arrives.

Local by default (a Ray instance on this machine, one worker a core), or a running
cluster by address. The task is :func:`sim.sweep.task.execute`, which Ray ships by
reference: every worker imports it, the robot and the scenarios from the ``sim``
installed in its own environment, never from the submitting checkout. A run that raises,
falls or passes its time limit is a row (the task says how it ended); a worker process
that dies is retried by Ray (``max_retries``), and a run still lost after that is a row
too. A run that ignores its own time limit is cancelled (its worker killed) by the driver
``KILL_GRACE_S`` later. Ctrl-C stops the sweep with every finished row on disk.
"""

import os
import time
from collections.abc import Callable
from dataclasses import dataclass

from sim.errors import BadInput
from sim.sweep.keys import run_key
from sim.sweep.results import ResultsFile
from sim.sweep.spec import Sweep

#: Times Ray runs a task again after its worker process died.
MAX_RETRIES = 2
#: The driver cancels a task this long after its run's own time limit [s].
KILL_GRACE_S = 30.0


@dataclass
class SweepOutcome:
    """What one invocation did.

    Attributes:
        total: runs in the sweep (distinct keys).
        skipped: runs with a row already (resumed).
        ran: rows written by this invocation.
        failed: of those, rows whose run did not complete (fell, error, timeout, lost).
        workers: tasks run at a time.
        ray_start_s: time to start or join Ray [s].
        wall_s: wall time of the runs, after Ray was up [s].
    """

    total: int
    skipped: int
    ran: int = 0
    failed: int = 0
    workers: int = 0
    ray_start_s: float = 0.0
    wall_s: float = 0.0


def import_ray():
    """The ``ray`` module, or a :class:`BadInput` saying how to install it."""
    try:
        import ray
    except ImportError:
        raise BadInput(
            'sweeps run on Ray, which is not installed: pip install -e ".[sweep]" '
            '(or pip install "ray>=2.40")'
        ) from None
    return ray


def start_ray(address: str | None = None, workers: int | None = None) -> bool:
    """Start Ray here (or join the cluster at ``address``) unless it is up already.

    Args:
        address: a Ray cluster's address; None starts Ray on this machine.
        workers: CPUs a local Ray gets (default: this machine's).

    Returns:
        True when this call started it (the caller then shuts it down).
    """
    ray = import_ray()
    if ray.is_initialized():
        return False
    options = {"include_dashboard": False, "logging_level": "WARNING"}
    if address is None:
        options["num_cpus"] = workers or os.cpu_count() or 1
    ray.init(address=address, **options)
    return True


def run_specs(
    runs: list[dict],
    workers: int | None = None,
    timeout_s: float | None = None,
    use_ray: bool = True,
    task: Callable | None = None,
    on_row: Callable[[int, dict], None] | None = None,
) -> list:
    """Run a batch of run specs; their rows (:func:`sim.sweep.task.execute`), in order.

    With ``use_ray``, the runs are Ray tasks, ``workers`` at a time (default: the CPUs
    Ray has), on the Ray this process has started (:func:`start_ray`, which this calls
    when Ray is not up; the caller shuts it down). Otherwise they run one after the other
    in this process. Either way a run gives the same row (the runs are deterministic),
    but for ``worker`` and ``run_wall_s``. Nothing is written to disk and nothing resumed:
    this is for drivers whose next batch depends on this one (a bisection).

    Args:
        runs: the run specs.
        workers: tasks at a time (Ray only).
        timeout_s: per-run time limit [s] (None: none).
        use_ray: run them as Ray tasks.
        task: what runs a spec, ``task(run, timeout_s)``, instead of
            :func:`~sim.sweep.task.execute`: a module-level function (Ray ships it by
            reference), whose answer comes back as it is (the bench's full-model runs
            return their per-solve costs).
        on_row: called with (index in ``runs``, row) as each row arrives, so a driver
            can keep it (write it to a results file) before the batch ends.

    Returns:
        One answer per spec, in the order of ``runs``; a task lost past its retries is a
        ``lost`` row.
    """
    from sim.sweep.task import execute

    task = task or execute
    if not use_ray:
        rows = []
        for index, run in enumerate(runs):
            rows.append(task(run, timeout_s))
            if on_row is not None:
                on_row(index, rows[-1])
        return rows
    ray = import_ray()
    start_ray(None, workers)
    at_a_time = max(1, workers or int(ray.cluster_resources().get("CPU", 1)))
    remote = ray.remote(num_cpus=1, max_retries=MAX_RETRIES, retry_exceptions=False)(task)
    rows: list = [None] * len(runs)
    in_flight: dict = {}  # ref -> index
    pending = list(reversed(range(len(runs))))
    while pending or in_flight:
        while pending and len(in_flight) < at_a_time:
            index = pending.pop()
            in_flight[remote.remote(runs[index], timeout_s)] = index
        ready, _ = ray.wait(list(in_flight), num_returns=1)
        for ref in ready:
            index = in_flight.pop(ref)
            try:
                rows[index] = ray.get(ref)
            except ray.exceptions.RayError as error:
                rows[index] = _lost_row(runs[index], error)
            if on_row is not None:
                on_row(index, rows[index])
    return rows


def where_sim_is() -> str:
    """Where this process imports ``sim`` from, and its version (a worker says it first)."""
    import socket
    from importlib.metadata import version

    import sim

    return f"{socket.gethostname()}: sim {version('sim')} from {os.path.dirname(sim.__file__)}"


def _lost_row(run: dict, error: Exception) -> dict:
    """The row of a run whose task never returned (its worker died past the retries)."""
    message = str(error).strip().splitlines()[0] if str(error).strip() else ""
    return {
        "key": run_key(run),
        "end": "lost",
        "fell": None,
        "error": f"{type(error).__name__}: {message}"[:500],
        "summary": None,
    }


def run_sweep(
    sweep: Sweep,
    results: ResultsFile,
    address: str | None = None,
    workers: int | None = None,
    timeout_s: float | None = None,
    log: Callable[[str], None] = print,
) -> SweepOutcome:
    """Run the sweep's runs that have no row in ``results`` yet.

    Args:
        sweep: the runs.
        results: the file rows are appended to (and read to resume).
        address: a Ray cluster's address (``auto``, ``ray://host:10001``, ``host:6379``);
            None starts Ray here, unless this process has started it already.
        workers: tasks at a time (default: the CPUs Ray has).
        timeout_s: per-run time limit [s] (default the sweep's).
        log: where progress lines go.
    """
    limit_s = timeout_s if timeout_s is not None else sweep.timeout_s
    todo, seen = [], set()
    for index, run in enumerate(sweep.runs):
        key = run_key(run)
        if key not in seen:
            seen.add(key)
            todo.append((index, run))
    done = results.finished_keys()
    outcome = SweepOutcome(total=len(todo), skipped=sum(run_key(r) in done for _, r in todo))
    todo = [(i, r) for i, r in todo if run_key(r) not in done]
    if outcome.skipped:
        log(f"resuming: {outcome.skipped} of {outcome.total} runs have a row already")
    if not todo:
        return outcome

    ray = import_ray()
    start = time.perf_counter()
    started_here = start_ray(address, workers)
    outcome.ray_start_s = time.perf_counter() - start
    outcome.workers = max(1, workers or int(ray.cluster_resources().get("CPU", 1)))
    log(
        f"{len(todo)} runs on {outcome.workers} workers (Ray up in {outcome.ray_start_s:.1f} s); "
        f"rows to {results.path}"
    )
    from sim.sweep.task import execute

    log(f"a worker imports {ray.get(ray.remote(num_cpus=1)(where_sim_is).remote())}")
    remote = ray.remote(num_cpus=1, max_retries=MAX_RETRIES, retry_exceptions=False)(execute)
    in_flight: dict = {}  # ref -> (index, run, submitted at [s])
    pending = list(reversed(todo))
    begin = time.perf_counter()
    try:
        while pending or in_flight:
            while pending and len(in_flight) < outcome.workers:
                index, run = pending.pop()
                in_flight[remote.remote(run, limit_s)] = (index, run, time.perf_counter())
            ready, _ = ray.wait(list(in_flight), num_returns=1, timeout=1.0)
            for ref in ready:
                index, run, _ = in_flight.pop(ref)
                try:
                    row = ray.get(ref)
                except ray.exceptions.RayError as error:
                    row = _lost_row(run, error)
                if row["end"] == "interrupted":
                    # Ctrl-C reached the worker too: not a finished run, a resume redoes it
                    continue
                _write(results, row, run, index, outcome, log)
            now = time.perf_counter()
            for ref, (index, run, submitted) in list(in_flight.items()):
                if now - submitted > limit_s + KILL_GRACE_S:
                    ray.cancel(ref, force=True)
                    del in_flight[ref]
                    row = _lost_row(run, TimeoutError(f"killed after {now - submitted:.0f} s"))
                    _write(results, {**row, "end": "timeout"}, run, index, outcome, log)
    except KeyboardInterrupt:
        log(
            f"interrupted: {outcome.skipped + outcome.ran} of {outcome.total} runs have a row; "
            "the same command resumes"
        )
        raise
    finally:
        outcome.wall_s = time.perf_counter() - begin
        results.close()
        if started_here:
            ray.shutdown()
    return outcome


def _write(results, row, run, index, outcome, log) -> None:
    results.append(row, run, index)
    outcome.ran += 1
    ok = row["end"] == "completed"
    outcome.failed += not ok
    note = "" if ok else f" {row['end']}" + (f": {row['error']}" if row.get("error") else "")
    log(f"[{outcome.skipped + outcome.ran}/{outcome.total}] run {index} {row['key']}{note}")
