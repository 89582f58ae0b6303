"""Alternate 1- and 2-worker runs of the 20-run sweep; print wall times and Ray start-up."""

import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PY = sys.executable
SPEC = str(Path(__file__).resolve().parents[2] / "sweeps" / "bench20.toml")
OUT = tempfile.mkdtemp(prefix="sweep-speedup-")
#: RAY_worker_niceness=0 in the environment runs the workers at the submitter's priority
ENV = dict(os.environ)
out = {1: [], 2: []}
ray_up = []
for rep, order in enumerate([(1, 2), (2, 1), (1, 2)]):
    for w in order:
        res = f"{OUT}/speed-{rep}-{w}.csv"
        load = os.getloadavg()[0]
        t = time.perf_counter()
        p = subprocess.run(
            [PY, "-m", "sim", "sweep", SPEC, "--workers", str(w), "--results", res],
            capture_output=True,
            text=True,
            cwd=OUT,
            env=ENV,
        )
        wall = time.perf_counter() - t
        up = float(re.search(r"Ray up in ([\d.]+) s", p.stderr).group(1))
        runs = float(re.search(r"now in ([\d.]+) s", p.stdout).group(1))
        out[w].append((wall, runs))
        ray_up.append(up)
        print(
            f"rep {rep} workers {w}: command {wall:.1f} s, runs {runs:.1f} s, ray up {up:.1f} s, "
            f"load1 {load:.2f}, rc {p.returncode}",
            flush=True,
        )
for w in (1, 2):
    print(
        w,
        "median command",
        statistics.median(a for a, _ in out[w]),
        "median runs",
        statistics.median(b for _, b in out[w]),
    )
print(
    "speed-up (runs)",
    statistics.median(b for _, b in out[1]) / statistics.median(b for _, b in out[2]),
)
print(
    "speed-up (command)",
    statistics.median(a for a, _ in out[1]) / statistics.median(a for a, _ in out[2]),
)
print("ray up median", statistics.median(ray_up), ray_up)
