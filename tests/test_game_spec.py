"""GameSpec.from_package: what a game package must define, and what it may override."""

from __future__ import annotations

import sys
import types

import pytest

from altruism_mj.contract import GameSpec
from altruism_mj.games import game_spec
from altruism_mj.games.hallway import HallwayBatch, HallwayConfig, full_speed
from altruism_mj.games.hallway import core as hallway_core
from altruism_mj.games.hallway import testset as hallway_testset


def _fake_package(monkeypatch, name: str, core: dict, testset: dict) -> str:
    """A package ``name`` with ``core`` and ``testset`` submodules holding the given names."""
    package = types.ModuleType(name)
    package.__path__ = []  # a package, with no env/bench_scene/captions modules on disk
    monkeypatch.setitem(sys.modules, name, package)
    for part, names in (("core", core), ("testset", testset)):
        module = types.ModuleType(f"{name}.{part}")
        module.__dict__.update(names)
        monkeypatch.setitem(sys.modules, f"{name}.{part}", module)
    return name


def _declared() -> dict:
    return dict(
        description="a hallway under another name",
        config_type=HallwayConfig,
        core=HallwayBatch,
        start_shape=(2,),
        policies={"full_speed": lambda config: full_speed},
        selfish="full_speed",
        altruist="full_speed",
        individual_reward="progress",
    )


CORE_NAMES = ("AGENTS", "REWARD_TERMS", "INDIVIDUAL_TERMS", "build_model", "random_action")


def test_the_built_in_specs_find_their_parts_by_name():
    spec = game_spec("hallway")
    assert spec.agents == hallway_core.AGENTS
    assert spec.reward_terms == hallway_core.REWARD_TERMS
    assert spec.test_version == hallway_testset.HALLWAY_VERSION
    assert spec.test_starts is hallway_testset.hallway_tests
    assert spec.generate_tests is hallway_testset.generate_hallway
    # the lazy parts name the conventional objects without importing them yet
    assert spec.env.__name__ == "HallwayEnv"
    assert spec.bench_scene.__name__ == "bench_scene"
    for name in ("stag_hunt", "room"):
        assert game_spec(name).env.__name__ == {"stag_hunt": "StagHuntEnv", "room": "RoomEnv"}[name]


def test_a_missing_name_is_one_line_naming_the_module_and_the_name(monkeypatch):
    core = {n: getattr(hallway_core, n) for n in CORE_NAMES if n != "random_action"}
    tests = {"lane_tests": hallway_testset.hallway_tests, "LANE_VERSION": 1}
    name = _fake_package(monkeypatch, "lane", core, tests)
    with pytest.raises(ImportError, match=r"^game 'lane': lane.core defines no 'random_action'$"):
        GameSpec.from_package(name, **_declared())
    core["random_action"] = hallway_core.random_action
    name = _fake_package(monkeypatch, "lane", core, tests)
    with pytest.raises(ImportError, match=r"lane.testset defines no 'generate_lane'"):
        GameSpec.from_package(name, **_declared())


def test_found_parts_can_be_overridden_and_absent_modules_are_none(monkeypatch):
    core = {n: getattr(hallway_core, n) for n in CORE_NAMES}
    tests = {
        "lane_tests": hallway_testset.hallway_tests,
        "LANE_VERSION": 3,
        "generate_lane": hallway_testset.generate_hallway,
    }
    name = _fake_package(monkeypatch, "lane", core, tests)
    spec = GameSpec.from_package(name, **_declared(), test_version=7, agents=("a", "b"))
    assert (spec.name, spec.test_version, spec.agents) == ("lane", 7, ("a", "b"))
    assert spec.env is None and spec.bench_scene is None and spec.captions is None
    # a name given replaces the package's last part, also in the test set's three names
    with pytest.raises(ImportError, match=r"lane\.testset defines no 'other_tests'"):
        GameSpec.from_package(name, **_declared(), name="other")
