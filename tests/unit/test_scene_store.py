"""The scene model's store on a real SQLite file: durable, queried by XPath, never half-written."""

from __future__ import annotations

import sqlite3

import pytest

from common.errors import Rejected
from common.messages.scene import Hsi, SceneObjectBody, Symbolic, Visual
from services.scene_model.core import ModalityConverter
from services.scene_model.store import SceneStore


def body(object_id: str, kind: str = "cup", colour: str = "blue", owner: str = "Britta"):
    seen = Visual(frame="world", hsi=Hsi(h=220, s=0.8, i=0.4))
    return SceneObjectBody(
        id=object_id, type=kind, owner=owner, created=1.0, updated=1.0,
        symbolic=Symbolic(colour=colour), visual=seen,
    )  # fmt: skip


def test_objects_survive_reopening(tmp_path):
    path = tmp_path / "scene.sqlite"
    store = SceneStore(path)
    store.put(body("cup-1"), stamp=2.0)
    store.put(body("mug-1", "mug", "red", "Thomas"), stamp=3.0)
    store.remove("cup-1")
    store.close()
    again = SceneStore(path)
    assert set(again.objects) == {"mug-1"}
    assert again.objects["mug-1"].owner == "Thomas"
    mode = sqlite3.connect(path).execute("PRAGMA journal_mode").fetchone()[0]
    assert mode == "wal"


def test_ids_are_never_given_twice_even_after_a_restart(tmp_path):
    path = tmp_path / "scene.sqlite"
    first = SceneStore(path)
    ids = [first.new_id("cup"), first.new_id("cup"), first.new_id("mug")]
    first.close()
    ids.append(SceneStore(path).new_id("cup"))
    assert ids == ["cup-1", "cup-2", "mug-1", "cup-3"]


def test_xpath_selects_over_the_stored_documents(tmp_path):
    store = SceneStore(tmp_path / "scene.sqlite")
    store.put(body("cup-1"), 1.0)
    store.put(body("cup-2", colour="red"), 1.0)
    store.put(body("mug-1", "mug", owner="Thomas"), 1.0)
    blue = store.select("//symbolic[@colour='blue']")
    assert sorted(b.id for b in blue) == ["cup-1", "mug-1"]
    assert [b.id for b in store.select("/scene:SceneObject[@owner='Thomas']")] == ["mug-1"]
    assert len(store.select("//visual/hsi[@h > 200]", limit=2)) == 2


def test_a_bad_xpath_is_refused_with_the_reason(tmp_path):
    store = SceneStore(tmp_path / "scene.sqlite")
    store.put(body("cup-1"), 1.0)
    with pytest.raises(Rejected, match=r"XPath '//symbolic\[': Invalid expression"):
        store.select("//symbolic[")
    with pytest.raises(Rejected, match="XPath"):
        store.select("//nope:thing")


def test_an_invalid_object_is_not_stored_and_the_store_stays_intact(tmp_path):
    path = tmp_path / "scene.sqlite"
    store = SceneStore(path)
    store.put(body("cup-1"), 1.0)
    broken = body("cup-2").model_copy(update={"type": "not a name!"})  # breaks the schema
    with pytest.raises(Exception, match="breaks its schema"):
        store.put(broken, 2.0)
    store.close()
    assert set(SceneStore(path).objects) == {"cup-1"}


def test_learned_associations_are_kept(tmp_path):
    path = tmp_path / "scene.sqlite"
    store = SceneStore(path)
    converter = ModalityConverter()
    store.add_association(converter.learn("colour", "turquoise", Hsi(h=175, s=0.7, i=0.55)))
    store.close()
    reloaded = ModalityConverter()
    reloaded.table += SceneStore(path).associations()
    assert reloaded.to_symbolic("colour", Hsi(h=176, s=0.7, i=0.5)).symbolic == "turquoise"
