"""The supervisor's health policy, driven step by step with made-up time."""

from __future__ import annotations

import pytest

from services.supervisor.core import (
    Changed,
    Kill,
    RestartPolicy,
    Spawn,
    State,
    Supervision,
    Terminate,
)

POLICY = RestartPolicy(
    max_restarts=2,
    window=10.0,
    backoff_initial=0.5,
    backoff_max=1.5,
    ready_timeout=3.0,
    stop_grace=2.0,
)


def spawns(actions):
    return [a.name for a in actions if isinstance(a, Spawn)]


def make(*names):
    return Supervision(list(names), POLICY)


def ready(sup, name, pid, now):
    sup.spawned(name, pid, now)
    return sup.token(name, True, now)


def test_services_start_one_after_another():
    sup = make("a", "b", "c")
    assert spawns(sup.start(0.0)) == ["a"]
    assert sup.phase == "starting"
    assert spawns(ready(sup, "a", 11, 0.5)) == ["b"]
    assert spawns(ready(sup, "b", 12, 1.0)) == ["c"]
    assert spawns(ready(sup, "c", 13, 1.5)) == []
    assert sup.phase == "running"
    assert all(r.state is State.READY for r in sup.records.values())


def test_a_crash_is_restarted_after_a_doubling_backoff():
    sup = make("a")
    sup.start(0.0)
    ready(sup, "a", 11, 0.1)
    sup.exited("a", -9, 1.0)
    record = sup.records["a"]
    assert record.state is State.BACKOFF
    assert "killed by SIGKILL" in record.reason
    assert sup.tick(1.4) == []
    assert spawns(sup.tick(1.5)) == ["a"]
    assert record.restarts == 1
    ready(sup, "a", 12, 2.0)
    sup.exited("a", 1, 2.5)
    assert record.due == pytest.approx(2.5 + 1.0)  # second crash in the window: twice the delay


def test_too_many_crashes_in_the_window_fail_the_service_and_the_rest_goes_on():
    sup = make("a", "b")
    sup.start(0.0)
    now = 0.0
    for pid in (11, 12, 13):
        sup.spawned("a", pid, now)
        actions = sup.exited("a", 3, now + 0.1)
        now = sup.records["a"].due or now
        sup.tick(now)
    record = sup.records["a"]
    assert record.state is State.FAILED
    assert "3 crashes within 10 s" in record.reason
    assert record.restarts == 2
    assert spawns(actions) == ["b"]  # the ordered start moves on past a failed service


def test_crashes_outside_the_window_are_forgotten():
    sup = make("a")
    sup.start(0.0)
    for i, t in enumerate([0.0, 20.0, 40.0, 60.0]):
        sup.spawned("a", 10 + i, t)
        sup.exited("a", 1, t + 0.1)
        assert sup.records["a"].state is State.BACKOFF
        sup.tick(sup.records["a"].due)


def test_a_service_without_a_token_in_time_is_killed_and_counted_as_a_crash():
    sup = make("a")
    sup.start(0.0)
    sup.spawned("a", 11, 0.0)
    assert sup.tick(2.9) == []
    actions = sup.tick(3.0)
    assert Kill("a") in actions
    sup.exited("a", -9, 3.1)
    assert "killed by the supervisor" in sup.records["a"].reason
    assert sup.records["a"].state is State.BACKOFF


def test_a_lost_token_gives_the_service_time_to_come_back():
    sup = make("a")
    sup.start(0.0)
    ready(sup, "a", 11, 0.0)
    sup.token("a", False, 5.0)
    assert sup.records["a"].state is State.STARTING
    sup.token("a", True, 6.0)
    assert sup.records["a"].state is State.READY
    sup.token("a", False, 7.0)
    assert Kill("a") in sup.tick(10.0)


def test_tokens_of_unknown_services_are_ignored():
    sup = make("a")
    sup.start(0.0)
    assert sup.token("stranger", True, 1.0) == []


def test_stop_terminates_in_reverse_order_then_kills_the_stubborn():
    sup = make("a", "b", "c")
    sup.start(0.0)
    ready(sup, "a", 11, 0.0)
    ready(sup, "b", 12, 0.0)
    sup.spawned("c", 13, 0.0)
    actions = sup.stop(1.0)
    assert [a.name for a in actions if isinstance(a, Terminate)] == ["c", "b", "a"]
    assert sup.stop(1.0) == []
    sup.exited("a", 0, 1.5)
    sup.exited("b", 0, 1.5)
    assert not sup.done
    assert sup.tick(2.9) == []
    assert sup.tick(3.0) == [Kill("c"), Changed("c")]
    sup.exited("c", -9, 3.1)
    assert sup.done
    assert all(r.state is State.STOPPED for r in sup.records.values())
    assert sup.tick(4.0) == []


def test_stop_during_backoff_does_not_restart():
    sup = make("a")
    sup.start(0.0)
    ready(sup, "a", 11, 0.0)
    sup.exited("a", 1, 1.0)
    sup.stop(1.1)
    assert sup.done
    assert spawns(sup.tick(100.0)) == []


@pytest.mark.parametrize(
    ("field", "value"),
    [("max_restarts", -1), ("window", 0.0), ("backoff_factor", 0.5), ("ready_timeout", 0.0)],
)
def test_bad_policy_values_are_refused_with_the_range(field, value):
    with pytest.raises(ValueError, match=f"{field} must be in"):
        RestartPolicy(**{field: value})


def test_names_must_be_unique():
    with pytest.raises(ValueError, match="unique"):
        Supervision(["a", "a"], POLICY)
