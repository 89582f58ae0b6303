"""``python -m sim COMMAND``: the command line (:mod:`sim.cli.main`)."""

from sim.cli.main import run_program

if __name__ == "__main__":
    run_program()
