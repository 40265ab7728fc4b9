"""Speech understanding: the utterances of the seed's dialogs, and the ones around them."""

from __future__ import annotations

import pytest

from services.dialog.understanding import Meaning, understand

CASES = [
    # the seed's Fig. 6 dialog (Thomas speaking)
    ("This is my mug", Meaning("inform", gesture=True, object_type="mug", owner="Thomas")),
    ("It's blue", Meaning("answer", colour="blue")),
    ("The mug is my favourite one",
     Meaning("inform", object_type="mug", owner="Thomas", description="favourite")),
    # the OAS paper's example
    ("This is Britta's blue cup",
     Meaning("inform", gesture=True, object_type="cup", colour="blue", owner="Britta")),
    ("This is my blue cup",
     Meaning("inform", gesture=True, object_type="cup", colour="blue", owner="Thomas")),
    # questions
    ("Where is my blue cup?",
     Meaning("query", object_type="cup", colour="blue", owner="Thomas", asks="location")),
    ("What colour is the mug?", Meaning("query", object_type="mug", asks="colour")),
    ("Whose ball is that?", Meaning("query", gesture=True, object_type="ball", asks="owner")),
    ("Is this your ball?",
     Meaning("query", gesture=True, object_type="ball", owner="robot", asks="yes_no")),
    # short answers, choices, corrections
    ("the left one", Meaning("answer", relation="left of")),
    ("The right one", Meaning("answer", relation="right of")),
    ("blue", Meaning("answer", colour="blue")),
    ("no, the red one", Meaning("correct", colour="red")),
    ("No, it is Anna's", Meaning("correct", owner="Anna")),
    ("It is gray", Meaning("answer", colour="grey")),
    # relations with a landmark
    ("The cup under the table is mine",
     Meaning("inform", object_type="cup", owner="Thomas", relation="under", landmark="table")),
    ("That is my book next to the ball",
     Meaning("inform", gesture=True, object_type="book", owner="Thomas", relation="next to",
             landmark="ball")),
    # the conversation around it
    ("yes", Meaning("confirm")),
    ("no", Meaning("deny")),
    ("forget it", Meaning("cancel")),
    ("Cancel that", Meaning("cancel")),
    ("Never mind", Meaning("cancel")),
    ("Hello robot", Meaning("greet")),
    ("", Meaning("unknown")),
    ("la la la", Meaning("unknown")),
]  # fmt: skip


@pytest.mark.parametrize(("text", "meaning"), CASES, ids=[c[0] or "empty" for c in CASES])
def test_utterances_mean_what_they_say(text, meaning):
    assert understand(text, speaker="Thomas") == meaning


def test_my_is_whoever_speaks():
    assert understand("This is my cup", speaker="Britta").owner == "Britta"
    assert understand("This is my cup").owner is None  # nobody known speaks
