"""Speech understanding of typed utterances: rules over words, for BIRON's object dialogs.

BIRON's speech understanding turned recognised speech into the description the dialog
and the OAS work with (seed lines 7114–7300 and Fig. 4: ``<Object type="cup">``,
``<Gesture expected="yes">``, ``<Object color="blue">``, ``<Object owner="Britta">``).
This stub does the same from text, with rules rather than a grammar: deictic words ("this",
"that", "here") announce a pointing gesture; the lexicons give object types and colours;
"my", "mine" and "<Name>'s" give owners; "favourite" and the like give a description;
"the left one", "under the table" give relations; questions, short answers ("It's blue"),
corrections ("no, the red one"), confirmations and cancellation are told apart by their
first words.  Pure: text in, :class:`Meaning` out.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from typing import Literal

Act = Literal[
    "inform", "query", "answer", "correct", "confirm", "deny", "cancel", "greet", "unknown"
]

OBJECT_TYPES = {
    "cup": "cup", "cups": "cup", "mug": "mug", "mugs": "mug", "ball": "ball", "balls": "ball",
    "bottle": "bottle", "bottles": "bottle", "box": "box", "boxes": "box", "book": "book",
    "books": "book", "glass": "glass", "glasses": "glass", "plate": "plate", "plates": "plate",
    "table": "table", "chair": "chair", "thing": "thing", "object": "thing",
}  # fmt: skip
COLOURS = {
    "red", "green", "blue", "yellow", "orange", "purple", "white", "black", "grey", "brown",
    "pink", "turquoise", "transparent", "colourful",
}  # fmt: skip
SPELLINGS = {"gray": "grey", "colorful": "colourful", "favorite": "favourite"}
DESCRIPTIONS = {"favourite", "new", "old", "big", "small", "little", "large", "round"}
DEICTIC = {"this", "that", "these", "those", "here", "there"}
RELATIONS = {
    "under": "under", "below": "under", "beneath": "under", "on": "on", "behind": "behind",
    "beside": "next to", "next": "next to", "near": "next to", "left": "left of",
    "right": "right of", "in": "in", "front": "in front of",
}  # fmt: skip
CANCEL = {"cancel", "stop", "forget", "never mind", "nevermind", "abort"}
YES = {"yes", "yeah", "yep", "right", "correct", "exactly", "ok", "okay", "sure"}
GREETINGS = {"hello", "hi", "hey", "good morning", "good evening"}
QUESTION_WORDS = {"where", "what", "which", "whose", "who", "is", "do", "can", "how"}
ROBOT_NAMES = {"robot", "biron"}

_WORD = re.compile(r"[A-Za-z]+(?:'s)?|'s")


@dataclass(frozen=True)
class Meaning:
    """What an utterance says, as the dialog and the OAS need it.

    Attributes
    ----------
    act : str
        ``inform`` (a statement about an object), ``query`` (a question), ``answer`` (a
        short reply to the robot's question), ``correct`` ("no, the red one"), ``confirm``,
        ``deny``, ``cancel``, ``greet`` or ``unknown``.
    gesture : bool
        A deictic word announces a pointing gesture.
    object_type, colour, owner, description : str, optional
        The object's type, colour word, owner ("my" is the speaker) and description
        ("favourite").
    relation, landmark : str, optional
        Where it is: ``left of`` / ``right of`` alone select among candidates ("the left
        one"); with a landmark ("under the table") they place it.
    asks : str, optional
        What a question asks for: ``location``, ``colour``, ``owner``, ``type`` or ``yes_no``.
    """

    act: Act
    gesture: bool = False
    object_type: str | None = None
    colour: str | None = None
    owner: str | None = None
    description: str | None = None
    relation: str | None = None
    landmark: str | None = None
    asks: str | None = None


def _words(text: str) -> list[str]:
    return [SPELLINGS.get(w.lower(), w.lower()) for w in _WORD.findall(text.replace("’", "'"))]


def _owner(words: list[str], raw: list[str], speaker: str | None) -> str | None:
    for i, word in enumerate(words):
        if word in ("my", "mine"):
            return speaker
        if word in ("your", "yours"):
            return "robot"
        if word.endswith("'s") and len(word) > 2:
            name = raw[i][:-2]
            if name.lower() not in ("it", "that", "this", "what", "where", "who", "there", "here"):
                return name[:1].upper() + name[1:]
    return None


def _relation(words: list[str]) -> tuple[str | None, str | None]:
    for i, word in enumerate(words):
        relation = RELATIONS.get(word)
        if relation is None:
            continue
        if word == "in" and (i + 1 >= len(words) or words[i + 1] != "front"):
            continue
        if word in ("left", "right") and i + 1 < len(words) and words[i + 1] in ("one", "cup"):
            return relation, None  # "the left one": a choice among the candidates
        rest = [w for w in words[i + 1 :] if w not in ("the", "a", "of", "to", "front", "side")]
        landmark = next((OBJECT_TYPES[w] for w in rest if w in OBJECT_TYPES), None)
        if word in ("left", "right") and landmark is None:
            return relation, None
        if landmark is not None:
            return relation, landmark
    return None, None


def understand(text: str, speaker: str | None = None) -> Meaning:
    """The meaning of one typed utterance by ``speaker`` (the owner "my" refers to)."""
    raw = _WORD.findall(text.replace("’", "'"))
    words = _words(text)
    if not words:
        return Meaning("unknown")
    joined = " ".join(words)
    relation, landmark = _relation(words)
    types = [OBJECT_TYPES[w] for w in words if w in OBJECT_TYPES]
    if landmark is not None and landmark in types:
        types.remove(landmark)  # "the cup under the table": the cup is the object
    said = Meaning(
        "unknown",
        gesture=any(w in DEICTIC for w in words),
        object_type=next(iter(types), None),
        colour=next((w for w in words if w in COLOURS), None),
        owner=_owner(words, raw, speaker),
        description=next((w for w in words if w in DESCRIPTIONS), None),
        relation=relation,
        landmark=landmark,
    )
    content = any((said.object_type, said.colour, said.owner, said.relation, said.description))
    first = words[0]
    if first in CANCEL or joined.startswith(("never mind", "forget it", "stop it")):
        return Meaning("cancel")
    if first in GREETINGS or joined.startswith(("good morning", "good evening")):
        return Meaning("greet")
    if first in ("no", "not"):
        return replace(said, act="correct") if content else Meaning("deny")
    if first in YES and len(words) <= 3:
        return Meaning("confirm")
    if text.strip().endswith("?") or (first in QUESTION_WORDS and len(words) > 1):
        return replace(said, act="query", asks=_asks(words))
    if first in ("it", "its", "it's") and said.object_type is None and content:
        return replace(said, act="answer")  # "It's blue", "It is Britta's"
    if first in DEICTIC or "is" in words or "are" in words:
        return replace(said, act="inform")
    return replace(said, act="answer") if content else said


def _asks(words: list[str]) -> str:
    first = words[0]
    if first == "where":
        return "location"
    if first == "whose" or first == "who":
        return "owner"
    if first in ("what", "which") and len(words) > 1 and words[1] in ("colour", "color"):
        return "colour"
    if first in ("what", "which"):
        return "type"
    return "yes_no"
