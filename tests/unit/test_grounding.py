"""The grounding stack: exchanges, their relations, and the seed's Fig. 6 dialog."""

from __future__ import annotations

import pytest

from services.dialog.grounding import GroundingError, GroundingStack, InteractionUnit
from services.dialog.understanding import understand


def user(text: str) -> InteractionUnit:
    return InteractionUnit("user", verbal=understand(text, speaker="Thomas"))


def robot(text: str, **domain) -> InteractionUnit:
    return InteractionUnit("robot", verbal=text, domain=domain)


def test_the_fig_6_dialog_grounds_through_a_clarification():
    stack = GroundingStack()
    u1 = stack.present(user("This is my mug"))
    # no mug known, no gesture seen: the robot asks, a support exchange on top of U1
    stack.present(robot("What colour is it?", callback="need_info"), "support")
    done = stack.accept(user("It's blue"))
    assert done.exchange.acceptance.verbal.colour == "blue"
    assert done.retry is u1 and stack.top is u1  # U1 is tried again, now with the colour
    finished = stack.accept(robot("OK, this is your blue mug", stored="mug-1"))
    assert finished.exchange is u1 and finished.retry is None and stack.top is None
    # "The mug is my favourite one": a new task, grounded at once from the scene model
    stack.present(user("The mug is my favourite one"))
    stack.accept(robot("OK, your favourite mug", updated="mug-1"))
    assert [e.relation for e in stack.history] == ["support", "default", "default"]
    assert all(e.grounded for e in stack.history) and stack.exchanges == []


def test_a_correction_updates_the_account_below_it():
    stack = GroundingStack()
    first = stack.present(user("This is my cup"))
    stack.present(user("no, the red one"), "correct")
    done = stack.accept(robot("The red one, then"))
    assert done.retry is first
    assert done.exchange.presentation.verbal.colour == "red"


def test_delete_drops_every_ungrounded_exchange():
    stack = GroundingStack()
    stack.present(user("This is my cup"))
    stack.present(robot("Which one, the left or the right one?"), "support")
    stack.present(user("forget it"), "delete")
    done = stack.accept(robot("OK"))
    assert len(done.dropped) == 2 and stack.top is None


def test_what_cannot_be_grounded_is_refused():
    stack = GroundingStack()
    with pytest.raises(GroundingError, match="no exchange to accept"):
        stack.accept(robot("OK"))
    with pytest.raises(GroundingError, match="support exchange needs an exchange"):
        stack.present(robot("What colour?"), "support")
    stack.present(user("This is my cup"))
    with pytest.raises(GroundingError, match="user cannot accept their own"):
        stack.accept(user("yes"))
