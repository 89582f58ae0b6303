"""``python -m sim COMMAND``: the command line (:mod:`sim.cli.main`)."""

import sys

from sim.cli.main import main

if __name__ == "__main__":
    sys.exit(main())
