"""Progress bars: drawn on a terminal only, never with CI set; step lines move them."""

import io

from sim import progress


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_no_bar_off_a_terminal_or_in_ci(monkeypatch):
    monkeypatch.delenv("CI", raising=False)
    assert not progress.enabled(io.StringIO())
    assert progress.enabled(Terminal())
    monkeypatch.setenv("CI", "true")
    assert not progress.enabled(Terminal())


def test_off_a_terminal_every_line_is_printed_as_it_was(monkeypatch):
    monkeypatch.delenv("CI", raising=False)
    out = io.StringIO()
    lines = progress.Lines("bench", out)
    lines("[1/2] table 1 forward pulse")
    lines("stopping after 1 of 2 repeats")
    lines.close()
    assert out.getvalue().splitlines() == [
        "[1/2] table 1 forward pulse",
        "stopping after 1 of 2 repeats",
    ]


def test_on_a_terminal_step_lines_move_one_bar_and_notes_print(monkeypatch):
    monkeypatch.delenv("CI", raising=False)
    out = Terminal()
    lines = progress.Lines("bench", out)
    for i in range(1, 4):
        lines(f"[{i}/4] case {i}")
    assert lines._bar.n == 2 and lines._bar.total == 4  # line i starts run i
    lines("a note")
    lines.close()
    text = out.getvalue()
    assert "a note" in text and "bench" in text and "/4" in text


def test_a_silent_bar_costs_nothing_to_update(monkeypatch):
    monkeypatch.setenv("CI", "1")
    bar = progress.bar(6.0, "simulating", "s", Terminal())
    bar.update(0.1)
    bar.close()
