"""Where the commands write by default: ``recordings/`` under the user's working directory.

Outputs follow the user, not the installed package (which may be read-only): ``python -m sim
run`` writes ``./recordings/<scenario>-<basis>.rrd``, ``python -m sim bench`` its plots into
``./recordings/bench/``, and the figure ``./recordings/forward.png``. The folder is resolved when
a command runs, so a change of directory before the call is honoured.
"""

from pathlib import Path

#: The default output folder, relative to the working directory.
OUTPUT_DIR = Path("recordings")


def output_dir() -> Path:
    """The default output folder, ``recordings/`` under the current working directory."""
    return Path.cwd() / OUTPUT_DIR
