"""The import rules of docs/architecture.md: each package imports only the layers below it."""

import ast
import pathlib

import pytest

SRC = pathlib.Path(__file__).resolve().parents[1] / "src" / "sim"
SHARED = {
    "maths",
    "errors",
    "proxsuite_build",
    "files",
    "interrupts",
    "progress",
    "native_libraries",
}
#: package -> the sim packages it may import (besides itself and SHARED)
ALLOWED = {
    "planner": set(),
    "robot": set(),
    "world": {"robot"},
    "controller": {"planner", "robot"},
    "scenario": {"planner", "controller", "world"},
    "runs": {"scenario", "planner", "controller", "world", "robot"},
    "recording": {"runs", "planner", "scenario", "world", "robot"},
    "live": {"runs", "scenario", "planner", "controller", "world", "robot"},
    "cli": {"runs", "recording", "scenario", "planner", "bench", "live"},
    "sweep": {"runs", "scenario", "planner", "controller", "world"},
    "bench": {"runs", "recording", "scenario", "planner", "controller", "world", "robot", "sweep"},
}


def imported_packages(path: pathlib.Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("sim"):
            parts = node.module.split(".")
            if len(parts) > 1:
                names.add(parts[1])
            else:
                names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                if parts[0] == "sim" and len(parts) > 1:
                    names.add(parts[1])
    return names


@pytest.mark.parametrize("package", sorted(ALLOWED))
def test_a_package_imports_only_the_layers_below_it(package):
    for path in sorted((SRC / package).rglob("*.py")):
        extra = imported_packages(path) - ALLOWED[package] - SHARED - {package}
        assert not extra, f"{path.relative_to(SRC)} imports {sorted(extra)}"


def test_every_package_has_a_rule():
    packages = {p.name for p in SRC.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert packages == set(ALLOWED)


def test_the_shared_modules_import_only_each_other_and_main_only_the_cli():
    for name in SHARED:
        extra = imported_packages(SRC / f"{name}.py") - SHARED
        assert not extra, f"{name}.py imports {sorted(extra)}"
    assert imported_packages(SRC / "__main__.py") == {"cli"}
