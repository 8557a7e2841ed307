"""sitcalc.timers.timing: the one helper the stages time their steps with."""

from __future__ import annotations

import pytest

from sitcalc.timers import timing


def test_timing_stores_the_blocks_seconds_under_its_name_replacing_an_old_value() -> None:
    seconds: dict[str, float] = {"ground": -1.0, "other": 7.0}
    with timing("ground", seconds):
        total = sum(range(1000))
    assert total == 499500
    assert seconds["ground"] >= 0.0
    assert seconds["other"] == 7.0


def test_timing_records_nothing_for_a_block_that_raises() -> None:
    seconds: dict[str, float] = {}
    with pytest.raises(ValueError), timing("parse", seconds):
        raise ValueError("bad input")
    assert seconds == {}


def test_timing_appends_to_a_list_in_the_order_the_stages_ran() -> None:
    seconds: list[tuple[str, float]] = [("load", 0.5)]
    with timing("solve", seconds):
        pass
    with timing("solve", seconds):
        pass
    assert [name for name, _ in seconds] == ["load", "solve", "solve"]
    assert all(spent >= 0.0 for _, spent in seconds)
