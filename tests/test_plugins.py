"""Entry points: a broken plugin is one line that names it, not a traceback."""

from __future__ import annotations

from importlib.metadata import EntryPoint

import pytest

from altruism_mj import plugins
from altruism_mj.errors import ConfigError


def test_an_entry_point_that_cannot_be_imported_is_named_in_one_line(monkeypatch):
    broken = EntryPoint("lane", "no_such_package.lane:SPEC", "altruism_mj.test_group")
    monkeypatch.setattr(plugins, "entry_points", lambda group: [broken])
    monkeypatch.setattr(plugins, "_LOADED", set())
    with pytest.raises(ConfigError) as caught:
        plugins.load_entry_points("altruism_mj.test_group")
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith(
        "entry point 'lane = no_such_package.lane:SPEC' (altruism_mj.test_group) cannot be loaded"
    )
    assert "ModuleNotFoundError" in message
