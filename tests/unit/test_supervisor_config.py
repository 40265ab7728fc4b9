"""The system file: what it accepts and how it says what is wrong."""

from __future__ import annotations

import pytest

from common.errors import ConfigError
from services.supervisor.config import load_system, parse_system
from tests.conftest import ROOT


def test_the_deployed_system_file_parses():
    system = load_system(ROOT / "deploy" / "system.toml")
    names = [s.name for s in system.service]
    assert names[0] == "sensors" and "dialog" in names
    assert next(s for s in system.service if s.name == "sensors").nice > 0


def test_a_service_takes_a_niceness_from_0_to_19():
    table = '[[service]]\nname = "x"\nmodule = "tests.services.echo"\nnice = {}\n'
    assert parse_system(table.format(19)).service[0].nice == 19
    assert parse_system(table.format(0)).service[0].nice == 0
    for bad in (20, -1):
        with pytest.raises(ConfigError, match=rf"service\.0\.nice: .*\(found {bad}\)"):
            parse_system(table.format(bad))


@pytest.mark.parametrize(
    ("text", "problem"),
    [
        ('[[service]]\nname = "x"\nmodule = "no.such.module"\n', "cannot be found"),
        ('[[service]]\nname = "supervisor"\nmodule = "tests.services.echo"\n', "own names"),
        ("[supervisor\n", "not valid TOML"),
        ('[[service]]\nname = "x"\nmodule = "tests.services.echo"\ncolour = 1\n', "colour"),
    ],
)
def test_a_bad_system_file_names_its_problem(text, problem):
    with pytest.raises(ConfigError, match=problem):
        parse_system(text)
