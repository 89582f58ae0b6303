"""The scenarios shipped with the package, and loading a scenario by name or path."""

import tomllib
from importlib.resources import files
from pathlib import Path

from sim.errors import ScenarioError
from sim.scenario.parse import parse
from sim.scenario.spec import Scenario

#: The package folder holding the shipped scenarios (installed as files with the package).
_LIBRARY = "library"


def _library_dir() -> Path:
    """The folder of the shipped scenario TOMLs, inside the installed package."""
    return Path(str(files("sim.scenario").joinpath(_LIBRARY)))


def available() -> list[str]:
    """Names of the scenarios shipped with the package (``sim/scenario/library/``)."""
    return sorted(p.stem for p in _library_dir().glob("*.toml"))


def library_path(name: str) -> Path:
    """Path of a shipped scenario's TOML file, to read it or copy it as a starting point.

    Args:
        name: a scenario name, such as ``forward``.

    Raises:
        ScenarioError: if no shipped scenario has that name (the message lists them).
    """
    path = _library_dir() / f"{name}.toml"
    if not path.is_file():
        raise ScenarioError(
            f"unknown scenario {name!r}; available: {', '.join(available())} "
            "(or give a path to a .toml file)"
        )
    return path


def load(name_or_path: str) -> Scenario:
    """Load a scenario by name (``forward``) or by path to a TOML file."""
    path = Path(name_or_path)
    if path.suffix != ".toml":
        path = library_path(name_or_path)
    if not path.is_file():
        raise ScenarioError(f"scenario file {str(path)!r} does not exist")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise ScenarioError(f"{path}: not valid TOML: {err}") from None
    return parse(data, name=path.stem, source=str(path))
