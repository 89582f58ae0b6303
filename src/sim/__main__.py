"""``python -m sim COMMAND``: the command line (:mod:`sim.cli.main`)."""

import sys

from sim import interrupts
from sim.cli.main import main

if __name__ == "__main__":
    code = main()
    if sys.argv[1:2] in (["run"], ["teleop"]):
        interrupts.exit_now(code)  # outputs written: no teardown a late SIGTERM could kill
    sys.exit(code)
