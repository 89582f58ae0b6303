"""Ctrl-C a 20-run sweep half-way, resume it while SIGKILLing one worker, check each run once."""

import collections
import csv
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PY = sys.executable
SPEC = str(Path(__file__).resolve().parents[2] / "sweeps" / "bench20.toml")
RES = os.path.join(tempfile.mkdtemp(prefix="sweep-kill-"), "kill.csv")
CMD = [PY, "-m", "sim", "sweep", SPEC, "--workers", "2", "--results", RES]


def rows():
    """The results file's rows so far."""
    if not os.path.exists(RES):
        return []
    with open(RES, newline="") as f:
        return list(csv.DictReader(f))


def mine(session):
    """Ray worker processes of the session I started: pid, rss kB, args."""
    out = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            if os.getsid(int(pid)) != session:
                continue
            args = open(f"/proc/{pid}/cmdline", "rb").read().replace(b"\0", b" ").decode().strip()
            rss = [line for line in open(f"/proc/{pid}/status") if line.startswith("VmRSS")]
            out.append((int(pid), int(rss[0].split()[1]) if rss else 0, args[:90]))
        except (OSError, ProcessLookupError):
            pass
    return out


p = subprocess.Popen(
    CMD,
    cwd=os.path.dirname(RES),
    stdout=subprocess.PIPE,
    stderr=subprocess.STDOUT,
    text=True,
    start_new_session=True,
)
while len(rows()) < 8:
    time.sleep(0.2)
procs = mine(p.pid)
print("processes of the sweep (pid, RSS kB, command):")
for pr in sorted(procs, key=lambda x: -x[1]):
    print("  ", pr)
t = time.perf_counter()
os.killpg(p.pid, signal.SIGINT)  # Ctrl-C: SIGINT to the sweep's process group
out = p.communicate()[0]
print(f"Ctrl-C with {len(rows())} rows; exit {p.returncode} after {time.perf_counter() - t:.1f} s")
print("  tail:", out.strip().splitlines()[-3:])
time.sleep(1)
print("left over after Ctrl-C:", mine(p.pid))

p = subprocess.Popen(
    CMD,
    cwd=os.path.dirname(RES),
    stdout=subprocess.PIPE,
    stderr=subprocess.STDOUT,
    text=True,
    start_new_session=True,
)
start_rows = len(rows())
while len(rows()) < start_rows + 2:
    time.sleep(0.2)
workers = [pr for pr in mine(p.pid) if pr[2].startswith("ray::execute")]
print("busy workers:", workers)
victim = workers[0][0]
os.kill(victim, signal.SIGKILL)
print(f"SIGKILL worker {victim} at {len(rows())} rows")
out = p.communicate()[0]
print(f"resume exit {p.returncode}")
print(
    "\n".join(
        "  " + line
        for line in out.strip().splitlines()
        if "resuming" in line or "have a row" in line or "lost" in line or "Error" in line
    )
)
keys = collections.Counter(r["key"] for r in rows())
dry = subprocess.run(
    [PY, "-m", "sim", "sweep", SPEC, "--dry-run"], capture_output=True, text=True
).stdout.split("\n")
expected = {line.split()[1] for line in dry if line.strip()}
print(
    f"rows {sum(keys.values())}, distinct keys {len(keys)}, max count {max(keys.values())}, "
    f"all expected present {set(keys) == expected}"
)
print("ends:", collections.Counter(r["end"] for r in rows()))
print("workers seen:", collections.Counter(r["worker"] for r in rows()))
