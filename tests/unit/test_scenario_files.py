"""Scenario files: every shipped one loads, and a file may extend another."""

from __future__ import annotations

from pathlib import Path

import pytest

from common.errors import ConfigError
from services.sensors.__main__ import load_scenario
from services.sensors.core import World

SCENARIOS = sorted((Path(__file__).resolve().parents[2] / "deploy" / "scenarios").glob("*.toml"))


def test_there_are_the_default_and_the_oas_scenarios():
    names = {p.stem for p in SCENARIOS}
    assert {"default", "oas-ambiguous", "oas-no-gesture", "oas-out-of-view"} <= names


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_every_shipped_scenario_loads_and_its_script_fits(path):
    scenario = load_scenario(path)
    world = World(scenario)
    assert scenario.name == path.stem
    for actor in world.actors:
        assert actor.end <= world.duration  # the script ends before the scenario does


def test_a_file_extends_its_base_tables_merged_lists_replaced(tmp_path):
    (tmp_path / "base.toml").write_text(
        'name = "base"\nseed = 1\n[room]\nclutter = 10\nheight = 3.0\n'
        '[[objects]]\nid = "cup"\ntype = "cup"\ncolour = "red"\nposition = [2.0, 0.5]\n'
    )
    (tmp_path / "child.toml").write_text(
        'base = "base.toml"\nname = "child"\n[room]\nclutter = 99\n'
        '[[objects]]\nid = "ball"\ntype = "ball"\ncolour = "green"\nposition = [2.1, 0.6]\n'
    )
    scenario = load_scenario(tmp_path / "child.toml", seed=5)
    assert (scenario.name, scenario.seed) == ("child", 5)
    assert (scenario.room.clutter, scenario.room.height) == (99, 3.0)
    assert [o.id for o in scenario.objects] == ["ball"]


def test_bad_files_are_refused_with_the_file_named(tmp_path):
    with pytest.raises(ConfigError, match=r"cannot read scenario .*missing.toml"):
        load_scenario(tmp_path / "missing.toml")
    (tmp_path / "broken.toml").write_text("name = \n")
    with pytest.raises(ConfigError, match=r"broken.toml is not valid TOML"):
        load_scenario(tmp_path / "broken.toml")
    (tmp_path / "loop.toml").write_text('base = "loop.toml"\nname = "loop"\n')
    with pytest.raises(ConfigError, match="its bases include itself"):
        load_scenario(tmp_path / "loop.toml")
