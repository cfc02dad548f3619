"""The world's side of the tick barrier (world/lockstep.py) and the world node's run parameters
(core/runparams.py), without middleware: the rules docs/architecture.md §4 states."""

from __future__ import annotations

import dataclasses
import typing

import annotated_types
import pytest

from swarm_nav.core import types as t
from swarm_nav.core.runparams import WorldRunParams, check_run_params, field_errors
from swarm_nav.core.validation import DropCounter
from swarm_nav.world import lockstep
from swarm_nav.world.lockstep import LockstepBarrier, Poll

PERIOD_NS = 100_000_000


def nav(sender: int, tick: int) -> t.NavPayload:
    return t.NavPayload(sender, t.Role.D, tick, True, 1, True, 0.5, 0)


def cmd(v: float = 0.1) -> t.VelocityCommand:
    return t.VelocityCommand(v, 0.0)


def barrier(ids=(0, 1, 2), timeout_s=5.0, resend_s=1.0) -> LockstepBarrier:
    return LockstepBarrier(ids, PERIOD_NS, DropCounter(), timeout_s, resend_s)


def answer(b: LockstepBarrier, rid: int, tick: int) -> None:
    b.offer_transmission(nav(rid, tick))
    b.offer_command(rid, tick * PERIOD_NS, cmd())


# --- what arrives -----------------------------------------------------------------------------

def test_a_transmission_of_the_current_tick_is_kept_an_older_one_ignored_a_later_one_dropped():
    b = barrier()
    b.tick = 7
    b.offer_transmission(nav(1, 6))
    assert b.transmissions == {} and b.drops.total == 0
    b.offer_transmission(nav(1, 8))
    assert b.transmissions == {} and b.drops.as_dict()["by_reason"] == {"future_tick": 1}
    b.offer_transmission(nav(1, 7))
    assert b.transmissions == {1: nav(1, 7)} and b.drops.total == 1


def test_a_transmission_from_a_robot_not_on_the_roster_is_dropped_whatever_its_tick():
    b = barrier(ids=(0, 1))
    for tick in (0, 1):
        b.offer_transmission(nav(5, tick))
    assert b.transmissions == {}
    assert b.drops.as_dict()["by_reason"] == {"unknown_sender": 2}


def test_a_later_transmission_of_the_same_tick_replaces_the_earlier_one():
    b = barrier()
    first, second = nav(2, 0), nav(2, 0)._replace(cardinality=4)
    b.offer_transmission(first)
    b.offer_transmission(second)
    assert b.transmissions == {2: second}


def test_a_command_is_matched_by_its_stamp_in_whole_ticks():
    b = barrier()
    b.tick = 3
    b.offer_command(0, 2 * PERIOD_NS, cmd(0.1))  # older: ignored
    b.offer_command(0, 4 * PERIOD_NS, cmd(0.2))  # later: dropped
    b.offer_command(0, 3 * PERIOD_NS + 1, cmd(0.3))  # not a whole tick
    assert b.commands == {}
    assert b.drops.as_dict()["by_reason"] == {"bad_stamp": 1, "future_tick": 1}
    b.offer_command(0, 3 * PERIOD_NS, cmd(0.4))
    assert b.commands == {0: cmd(0.4)}


def test_a_stamp_off_by_a_nanosecond_below_the_tick_is_a_bad_stamp_too():
    b = barrier()
    b.tick = 3
    b.offer_command(1, 3 * PERIOD_NS - 1, cmd())
    assert b.commands == {} and b.drops.count(lockstep.BAD_STAMP) == 1


# --- the wait ---------------------------------------------------------------------------------

def test_a_robot_is_waited_for_until_it_gave_both_answers():
    b = barrier()
    b.open((0, 1, 2), now=10.0)
    b.offer_transmission(nav(0, 0))
    b.offer_command(1, 0, cmd())
    assert b.waiting() == [0, 1, 2]
    assert b.poll(10.1) == Poll(done=False)
    answer(b, 0, 0)
    answer(b, 1, 0)
    assert b.waiting() == [2]
    answer(b, 2, 0)
    assert b.poll(10.2) == Poll(done=True)


def test_open_forgets_the_replies_of_the_tick_before():
    b = barrier()
    b.open((0, 1, 2), now=0.0)
    for rid in (0, 1, 2):
        answer(b, rid, 0)
    assert b.poll(0.1).done
    b.tick = 1
    b.open((0, 1, 2), now=0.2)
    assert b.transmissions == {} and b.commands == {}
    assert b.waiting() == [0, 1, 2] and not b.poll(0.3).done


def test_only_the_live_robots_are_waited_for():
    b = barrier()
    b.open((0, 2), now=0.0)
    answer(b, 0, 0)
    answer(b, 2, 0)
    assert b.poll(0.0) == Poll(done=True)


def test_the_robots_that_have_not_answered_get_their_frame_again_every_resend_period():
    b = barrier(timeout_s=5.0, resend_s=1.0)
    b.open((0, 1, 2), now=100.0)
    answer(b, 1, 0)
    assert b.poll(100.99) == Poll(done=False)
    assert b.poll(101.0) == Poll(done=False, resend=(0, 2))
    # The period counts from the last resend, not from the tick's frames.
    assert b.poll(101.5) == Poll(done=False)
    answer(b, 0, 0)
    assert b.poll(102.0) == Poll(done=False, resend=(2,))
    assert b.poll(102.9) == Poll(done=False)


def test_a_robot_that_has_not_answered_within_the_timeout_is_declared_unresponsive():
    b = barrier(timeout_s=2.0, resend_s=0.5)
    b.open((0, 1, 2), now=50.0)
    answer(b, 0, 0)
    b.offer_command(2, 0, cmd())  # half an answer is no answer
    assert not b.poll(51.99).done
    # At the timeout: declared, not sent their frame again, and the wait is over.
    assert b.poll(52.0) == Poll(done=True, unresponsive=(1, 2))
    assert b.unresponsive_detail() == "no reply to tick 0 within 2 s"


def test_the_timeout_counts_from_the_tick_not_from_the_last_resend():
    b = barrier(timeout_s=1.5, resend_s=1.0)
    b.open((0,), now=0.0)
    assert b.poll(1.0).resend == (0,)
    assert b.poll(1.5) == Poll(done=True, unresponsive=(0,))


def test_the_replies_are_those_of_the_robots_still_live():
    b = barrier()
    b.open((0, 1, 2), now=0.0)
    answer(b, 0, 0)
    answer(b, 2, 0)
    b.offer_transmission(nav(1, 0))  # robot 1 half answered, then was declared unresponsive
    commands, transmissions = b.replies((0, 2))
    assert commands == {0: cmd(), 2: cmd()}
    assert transmissions == {0: nav(0, 0), 2: nav(2, 0)}


def test_the_detail_names_the_tick_waited_for():
    b = barrier(timeout_s=0.25)
    b.tick = 41
    assert b.unresponsive_detail() == "no reply to tick 41 within 0.25 s"


def test_a_wait_between_polls_is_at_most_the_resend_period_and_half_a_second():
    assert barrier(resend_s=0.3).wait_s == 0.3
    assert barrier(resend_s=1.0).wait_s == lockstep.MAX_WAIT_S == 0.5


# --- the world node's run parameters ----------------------------------------------------------

def test_the_defaults_pass_the_checks():
    check_run_params(WorldRunParams())
    assert field_errors(WorldRunParams()) == []


@pytest.mark.parametrize(("change", "message"), [
    ({"mode": "fast"}, "parameter mode: 'fast'; allowed: lockstep, realtime"),
    ({"realtime_rate": -1.0}, "parameter realtime_rate: -1.0; must be >= 0"),
    ({"realtime_rate": float("nan")}, "parameter realtime_rate: nan; must be >= 0"),
    ({"emulate": "webots"}, "parameter emulate: 'webots'; allowed: none, epuck_ros2"),
    ({"emulate": "epuck_ros2"}, "parameter emulate: epuck_ros2 needs mode realtime"),
    ({"unresponsive_timeout_s": 0.0}, "parameter unresponsive_timeout_s: 0.0; must be > 0"),
    ({"resend_period_s": -1.0}, "parameter resend_period_s: -1.0; must be > 0"),
    ({"robot_poses": (0.0, 0.0)}, "robot_ids, robot_roles and robot_poses (3 per robot)"),
])
def test_a_bad_parameter_is_named(change, message):
    with pytest.raises(ValueError, match="^" + message.replace("(", r"\(").replace(")", r"\)")):
        check_run_params(dataclasses.replace(WorldRunParams(), **change))


def test_the_inline_roster_is_not_checked_when_a_roster_file_is_given():
    check_run_params(WorldRunParams(roster_file="roster.yaml", robot_poses=()))
    check_run_params(WorldRunParams(mode="realtime", emulate="epuck_ros2"))


SHARED_WITH_THE_CONFIG = ("mode", "realtime_rate", "unresponsive_timeout_s", "startup_timeout_s",
                          "emulate")


@pytest.mark.parametrize("name", SHARED_WITH_THE_CONFIG)
def test_the_config_has_the_same_default_choices_and_bounds(name):
    """The orchestrator passes the config's runtime values through to the world node: both
    sides accept the same values (experiment/config.py RuntimeConfig)."""
    from swarm_nav.experiment.config import RuntimeConfig

    ours = next(f for f in dataclasses.fields(WorldRunParams) if f.name == name)
    theirs = RuntimeConfig.model_fields[name]
    assert theirs.default == ours.default
    choices = typing.get_args(theirs.annotation) if typing.get_origin(
        theirs.annotation) is typing.Literal else None
    assert choices == ours.metadata.get("choices")
    bounds = {key: getattr(m, key) for m in theirs.metadata
              if isinstance(m, annotated_types.BaseMetadata)
              and (key := type(m).__name__.lower()) in ("ge", "gt", "le")}
    assert bounds == {k: ours.metadata[k] for k in ("ge", "gt", "le") if k in ours.metadata}
