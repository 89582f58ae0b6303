import subprocess
import sys

import pytest


def python(code: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-W", "error", "-c", code], capture_output=True, text=True, timeout=60
    )


def test_importing_sim_loads_proxsuites_generic_build_and_leaves_its_cpu_checks_real():
    done = python(
        "import sim, proxsuite\n"
        "from proxsuite import instructionset\n"
        "print(proxsuite._submodule.__name__, type(instructionset.has_AVX2()).__name__)"
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["proxsuite.proxsuite_pywrap", "bool"]


def test_proxsuite_imported_before_sim_with_an_avx_build_is_a_warning():
    probe = python("import proxsuite; print(proxsuite._submodule.__name__)")
    if probe.stdout.strip() == "proxsuite.proxsuite_pywrap":
        pytest.skip("this CPU gets proxsuite's generic build anyway")
    done = python("import proxsuite\nimport sim")
    assert done.returncode != 0 and "Import sim before proxsuite" in done.stderr
