"""Progress bars with an ETA on the long jobs: runs, the bench, robustness, sweeps.

A thin layer over tqdm, so every command shows the same bar and stays quiet the same way:
no bar when stderr is not a terminal (a pipe, a log file, CI) or when ``CI`` is set to a
true value. The jobs already report each run with a line ``[i/n] what``; :class:`Lines`
turns such lines into bar steps and passes the other lines through.
"""

import os
import re
import sys

from tqdm import tqdm

#: ``[i/n] rest``: the per-run lines of the bench, robustness and sweeps.
STEP = re.compile(r"^\[(\d+)/(\d+)\]\s*(.*)$")


def enabled(stream=None) -> bool:
    """Whether to draw a bar: ``stream`` (stderr) is a terminal and CI is not set."""
    stream = sys.stderr if stream is None else stream
    if os.environ.get("CI", "").strip().lower() in ("1", "true", "yes"):
        return False
    isatty = getattr(stream, "isatty", None)
    return bool(isatty and isatty())


def bar(total: float, description: str, unit: str, stream=None) -> tqdm:
    """A bar to ``total`` (in ``unit``) on stderr; a silent one when not :func:`enabled`."""
    stream = sys.stderr if stream is None else stream
    return tqdm(
        total=total,
        desc=description,
        unit=unit,
        file=stream,
        disable=not enabled(stream),
        dynamic_ncols=True,
        leave=False,
        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.4g}/{total:.4g} {unit} "
        "[{elapsed}<{remaining}]{postfix}",
    )


class Lines:
    """A ``log(line)`` callable for the jobs: ``[i/n] ...`` lines move a bar, others print.

    On a terminal the bar shows how far the job is and its ETA, and the step's text as
    its label; elsewhere (or with CI set) every line is printed as it was, one per line,
    so logs keep them.

    Args:
        description: the bar's name (``bench``, ``robustness``, ``sweep``).
        stream: where to write (stderr).
    """

    def __init__(self, description: str, stream=None):
        self.stream = sys.stderr if stream is None else stream
        self.description = description
        self.quiet = not enabled(self.stream)
        self._bar: tqdm | None = None

    def __call__(self, line: str) -> None:
        """Show ``line``: a step of the bar, or a note above it."""
        step = STEP.match(line)
        if self.quiet:
            print(line, file=self.stream, flush=True)
            return
        if step is None:
            tqdm.write(line, file=self.stream)
            return
        done, total, what = int(step.group(1)), int(step.group(2)), step.group(3)
        if self._bar is None or self._bar.total != total:
            self.close()
            self._bar = bar(total, self.description, "runs", self.stream)
        self._bar.set_postfix_str(what[:60], refresh=False)
        self._bar.update(max(0, done - 1 - self._bar.n))  # line i starts run i

    def close(self) -> None:
        """End the bar (the job is done)."""
        if self._bar is not None:
            self._bar.update(self._bar.total - self._bar.n)
            self._bar.close()
            self._bar = None
