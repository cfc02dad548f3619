"""tests/waits.py judging a trial's exits: what the system tests accept as an orderly stop."""

from __future__ import annotations

import waits

HANG = "robot:4 (pid 99) exited with code -14 while stopping: its middleware teardown hung"


def trial(code: int, hangs: list[str]) -> dict:
    return {"teardown_hangs": hangs,
            "processes": [{"name": "world", "pid": 5, "exit_code": 0},
                          {"name": "robot:4", "pid": 99, "exit_code": code}],
            "robots": [{"id": 4, "process": "robot:4", "pid": 99, "exit_code": code}]}


def test_zero_and_a_reported_teardown_hang_are_in_order() -> None:
    assert waits.out_of_order_exits(trial(0, [])) == {}
    assert waits.out_of_order_exits(trial(waits.TEARDOWN_HUNG, [HANG])) == {}
    assert waits.out_of_order_exits(trial(waits.TEARDOWN_HUNG, [HANG]), "robots") == {}


def test_an_unreported_hang_a_kill_or_a_crash_is_not() -> None:
    assert waits.out_of_order_exits(trial(waits.TEARDOWN_HUNG, [])) == {"robot:4": -14}
    # reported for another process (same name, another pid) does not count
    other = HANG.replace("pid 99", "pid 98")
    assert waits.out_of_order_exits(trial(waits.TEARDOWN_HUNG, [other]), "robots") == {
        "robot:4 (robot 4)": -14}
    assert waits.out_of_order_exits(trial(-9, [HANG])) == {"robot:4": -9}
    assert waits.out_of_order_exits(trial(1, [])) == {"robot:4": 1}
    assert waits.out_of_order_exits(trial(None, [])) == {"robot:4": None}
