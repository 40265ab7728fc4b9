"""The scene model's logic: the modality converter's three cases, writes, forgetting."""

from __future__ import annotations

import math

import pytest

from common.messages.geometry import Vec3
from common.messages.scene import (
    Convert,
    Hsi,
    Match,
    SceneObjectBody,
    SceneWrite,
    Symbolic,
    Visual,
)
from services.scene_model.core import (
    ForgetPolicy,
    ModalityConverter,
    apply_write,
    matcher,
    obsolete,
)


def cup(colour: str | None = "blue", hsi: Hsi | None = None, updated: float = 100.0, **kw):
    visual = Visual(frame="world", hsi=hsi, position=Vec3(x=2.0, y=0.3, z=0.8))
    fields = dict(id="cup-1", type="cup", owner="Britta", created=50.0, updated=updated,
                  symbolic=Symbolic(colour=colour), visual=visual) | kw  # fmt: skip
    return SceneObjectBody(**fields)


class TestConverter:
    def test_red_covers_the_hues_round_zero(self):
        red = ModalityConverter().to_visual("colour", "red")
        assert red.outcome == "found" and red.range is not None
        assert (red.range.h_min, red.range.h_max) == (330, 20)  # the seed's Table 1
        for hue in (335.0, 359.0, 0.0, 19.0):
            assert red.range.contains(Hsi(h=hue, s=0.8, i=0.5))
        assert not red.range.contains(Hsi(h=100.0, s=0.8, i=0.5))

    def test_three_cases_of_the_seed(self):
        converter = ModalityConverter()
        assert converter.to_visual("colour", "blue").outcome == "found"
        assert converter.to_visual("colour", "transparent").outcome == "no_equivalent"
        assert converter.to_symbolic("colour", Hsi(h=175.0, s=0.7, i=0.55)).outcome == "unknown"

    def test_a_seen_colour_gets_the_name_of_the_range_it_is_in(self):
        found = ModalityConverter().to_symbolic("colour", Hsi(h=221.0, s=0.8, i=0.4))
        assert (found.outcome, found.symbolic) == ("found", "blue")
        grey = ModalityConverter().to_symbolic("colour", Hsi(h=10.0, s=0.05, i=0.5))
        assert grey.symbolic == "grey"

    def test_it_learns_a_new_name_and_uses_it_from_then_on(self):
        converter = ModalityConverter()
        teal = Hsi(h=175.0, s=0.7, i=0.55)
        answer = converter.answer(
            Convert(stamp=1, id="c", predicate="colour", symbolic="turquoise", hsi=teal,
                    want="symbolic", learn=True), stamp=2.0,
        )  # fmt: skip
        assert answer.outcome == "learned" and answer.corr == "c"
        assert converter.to_symbolic("colour", teal).symbolic == "turquoise"
        near = converter.to_symbolic("colour", Hsi(h=185.0, s=0.6, i=0.5))
        assert near.symbolic == "turquoise"  # a learned name wins over a built-in range
        visual = converter.to_visual("colour", "turquoise")
        assert visual.range is not None and visual.range.contains(teal)

    def test_relations_convert_to_rules(self):
        under = ModalityConverter().to_visual("relation", "under")
        assert (under.outcome, under.rule) == ("found", "O1.z < O2.z")

    def test_answers_name_the_request(self):
        answer = ModalityConverter().answer(
            Convert(stamp=1, id="c-9", predicate="colour", symbolic="red", want="visual"), stamp=3
        )
        assert (answer.corr, answer.outcome, answer.symbolic) == ("c-9", "found", "red")
        assert answer.range is not None


class TestWrites:
    def test_insert_gets_the_id_and_stamps_of_the_scene_model(self):
        write = SceneWrite(stamp=1, id="w", op="insert", object=cup())
        result = apply_write(write, None, "cup-7", now=200.0)
        assert result.outcome == "committed" and result.body is not None
        assert (result.body.id, result.body.created, result.body.updated) == ("cup-7", 200.0, 200.0)

    def test_update_keeps_id_and_created(self):
        stored = cup()
        write = SceneWrite(stamp=1, id="w", op="update", object_id="cup-1",
                           object=cup(name="favourite", id="x", created=0))  # fmt: skip
        result = apply_write(write, stored, "", now=300.0)
        assert result.body is not None
        assert (result.body.id, result.body.created, result.body.updated) == ("cup-1", 50.0, 300.0)
        assert result.body.name == "favourite"

    def test_an_update_may_not_turn_a_cup_into_a_ball(self):
        write = SceneWrite(stamp=1, id="w", op="update", object_id="cup-1", object=cup(type="ball"))
        result = apply_write(write, cup(), "", now=300.0)
        assert result.outcome == "refused" and "must not change the type" in (result.reason or "")

    def test_unknown_ids_are_not_found(self):
        write = SceneWrite(stamp=1, id="w", op="remove", object_id="cup-9")
        assert apply_write(write, None, "", now=1.0).outcome == "not_found"

    def test_match_by_colour_word_or_by_the_hue_seen(self):
        converter = ModalityConverter()
        assert matcher(Match(colour="blue"), converter)(cup("blue"))
        seen_only = cup(None, Hsi(h=225.0, s=0.7, i=0.4))
        assert matcher(Match(colour="blue", type="cup", owner="britta"), converter)(seen_only)
        assert not matcher(Match(colour="red"), converter)(seen_only)
        assert not matcher(Match(type="mug"), converter)(cup("blue"))


class TestForgetting:
    def test_old_positions_go_first_then_whole_objects(self):
        policy = ForgetPolicy(position_after=10.0, object_after=100.0)
        fresh, stale, ancient = (
            cup(updated=95.0),
            cup(id="c2", updated=80.0),
            cup(id="c3", updated=-5),
        )
        acts = {a.object_id: a for a in obsolete([fresh, stale, ancient], policy, now=100.0)}
        assert "cup-1" not in acts
        assert acts["c2"].body is not None and acts["c2"].body.visual.position is None
        assert acts["c2"].body.symbolic.colour == "blue"  # what the user said is kept
        assert acts["c3"].body is None

    def test_never_forgetting_objects_is_the_default(self):
        assert ForgetPolicy().object_after == math.inf
        with pytest.raises(ValueError, match="position_after must be a positive"):
            ForgetPolicy(position_after=0)
