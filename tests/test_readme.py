"""The README's Python example runs as written, and the README cites nothing outside the repo."""

import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_the_readme_python_example_runs(capsys):
    section = README.split("## From Python", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert len(code.strip().splitlines()) <= 15
    exec(compile(code, "README.md", "exec"), {})
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].startswith("[") and printed[1].startswith("False")  # errors; Talos up


def test_no_file_of_the_repository_cites_files_outside_it():
    pattern = re.compile(r"\.\./shared/|shared/(DESIGN|STYLE|paper|notes)|DESIGN\.md")
    for path in ROOT.rglob("*"):
        if path.is_file() and path.suffix in {".py", ".md", ".toml", ".xml", ".txt"}:
            if ".git" in path.parts or "venv" in str(path) or "egg-info" in str(path):
                continue
            if path.name == "test_readme.py":
                continue
            assert not pattern.search(path.read_text(errors="ignore")), path
