"""Tests of sim.bench.tick: its timers count each stage's calls and leave the code as it was."""

from sim.bench import tick


def test_every_stage_names_a_method_of_the_loop():
    for methods in tick.STAGES.values():
        for owner, name in methods:
            assert callable(owner.__dict__[name]), (owner, name)


def test_timers_record_each_call_and_restore_the_methods():
    class Stage:
        def work(self, x):
            return 2 * x

    original = Stage.__dict__["work"]
    calls: dict = {}
    with tick._timed({"work": ((Stage, "work"),)}, calls):
        assert Stage().work(3) == 6
        Stage().work(1)
        assert Stage.__dict__["work"] is not original
    assert len(calls[("work", "work")]) == 2
    assert all(duration >= 0 for duration in calls[("work", "work")])
    assert Stage.__dict__["work"] is original
