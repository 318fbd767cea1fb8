"""The frozen protocol (bench/suites.py): its hash follows every test parameter and seed,
the validation split mirrors the test split on the training textures with its own seeds,
and suite groups resolve."""

from dataclasses import replace

import pytest

from deckland.bench import suites
from deckland.bench.suites import (
    GROUPS,
    SEED,
    SUITES,
    VALIDATION_SEED,
    protocol_hash,
    resolve_suites,
    sea_landing_tests,
    split_suites,
)
from deckland.bench.suites import Test as BenchTest


def test_the_protocol_hash_changes_with_any_test_parameter_or_seed(monkeypatch):
    before = protocol_hash()
    assert protocol_hash() == before and len(before) == 12
    assert protocol_hash("validation") != before
    changed = dict(SUITES)
    first = changed["detection"][0]
    changed["detection"] = [BenchTest(first.name, first.env_id, {**first.kwargs, "altitude": 19.0})]
    changed["detection"] += SUITES["detection"][1:]
    monkeypatch.setattr(suites, "SUITES", changed)
    assert protocol_hash() != before
    # The episode count sets which seeds a test runs: it is part of the protocol too.
    changed["detection"] = [replace(first, episodes=first.episodes + 1), *SUITES["detection"][1:]]
    assert protocol_hash() != before
    monkeypatch.setattr(suites, "SUITES", SUITES)
    monkeypatch.setattr(suites, "SPLITS", {"test": SEED + 1, "validation": VALIDATION_SEED})
    assert protocol_hash() != before


def test_thesis_tests_run_100_episodes_and_sea_tests_50_with_the_camera_tier():
    for name, tests in SUITES.items():
        for test in tests:
            at_sea = name.startswith("sea-")
            assert test.episodes == (50 if at_sea else 100)
            assert test.kwargs.get("camera_tier") == ("real" if at_sea else None)
            assert test.kwargs.get("aerodynamics", False) == at_sea


def test_the_validation_split_is_the_test_split_on_validation_textures():
    validation = split_suites("validation")
    for name, tests in validation.items():
        for test in tests:
            # The land's training textures; for water the held-out waters, never the test's.
            assert test.kwargs["textures"] in ("train", "water-validation")
            original = next(t for t in SUITES[name] if t.name == test.name)
            assert {**test.kwargs, "textures": original.kwargs["textures"]} == original.kwargs
    # The mosaic and cluttered scenes have no training counterpart: no validation test.
    assert [t.name for t in validation["detection"]] == [
        "uniform textures",
        "altitude 15 m",
        "altitude 10 m",
        "corrupted marker",
    ]
    assert len(validation["sea-landing"]) == len(SUITES["sea-landing"]) == 18
    with pytest.raises(ValueError, match="unknown split"):
        split_suites("train")


def test_the_sea_suites_cross_every_sea_state_with_every_wind_in_the_same_air_model():
    from deckland.bench.suites import SEA_STATES, SEA_WINDS

    for suite in ("sea-detection", "sea-descent", "sea-landing"):
        cases = {(t.kwargs["platform"], t.kwargs["wind"]) for t in SUITES[suite]}
        assert cases == {(f"usv-sea-state-{s}", w) for s in SEA_STATES for w in SEA_WINDS}
        # Drag and ground effect in the calm tests as well: the levels differ by the wind.
        assert all(t.kwargs["aerodynamics"] for t in SUITES[suite])
    names = [t.name for t in SUITES["sea-landing"]]
    assert "sea state 0" in names and "sea state 5, wind 10 m/s" in names


def test_groups_name_their_suites_once_each():
    assert resolve_suites(["sea"]) == list(GROUPS["sea"])
    assert resolve_suites(["landing", "thesis"])[0] == "landing"
    assert len(resolve_suites(["all", "sea"])) == len(SUITES)
    with pytest.raises(ValueError, match="unknown suite"):
        resolve_suites(["ocean"])


def test_a_validation_run_uses_its_own_seeds_and_says_so(tmp_path):
    from deckland.bench.report import write_report
    from deckland.bench.runner import run_bench

    test = run_bench(["random"], ["landing"], episodes=2, progress=False)
    validation = run_bench(["random"], ["landing"], episodes=2, progress=False, split="validation")
    assert {r["split"] for r in validation} == {"validation"}
    assert {r["protocol"] for r in validation} == {protocol_hash("validation")}
    assert {r["protocol"] for r in test} == {protocol_hash()}
    assert [r["per_texture"] for r in test] != [r["per_texture"] for r in validation]
    text = write_report(validation, 2, tmp_path).read_text()
    assert f"hash `{protocol_hash('validation')}`" in text and "**validation** split" in text


def test_a_landing_test_is_flown_with_either_control_form():
    """A landing test keeps its cases for an agent of set-points, on the continuous env;
    a detection test has no other form."""
    from deckland.envs.tasks import TASKS

    landing = SUITES["sea-landing"][0]
    assert landing.flown_by(("landing",)) is landing
    continuous = landing.flown_by(("continuous",))
    assert continuous.env_id == TASKS["continuous"].env_id
    assert (continuous.name, continuous.kwargs, continuous.episodes) == (
        landing.name,
        landing.kwargs,
        landing.episodes,
    )
    assert SUITES["detection"][0].flown_by(("continuous",)) is None


def test_the_sea_landing_tests_are_chosen_by_sea_state_and_wind():
    chosen = sea_landing_tests("validation", states=(1, 3), winds=(6.0,))
    assert [t.name for t in chosen] == ["sea state 1, wind 6 m/s", "sea state 3, wind 6 m/s"]
    assert all(t.kwargs["textures"] == "water-validation" for t in chosen)
    assert len(sea_landing_tests()) == len(SUITES["sea-landing"])


def test_a_landing_test_is_flown_on_the_step_its_agent_flies():
    """An agent on the continuous landing's short step (its ``control``) gets the test's
    env made with that step; the cases stay the same, and a Landing-v0 test or an agent
    that declares no step is left as it is."""
    from types import SimpleNamespace

    landing = SUITES["sea-landing"][0]
    continuous = landing.flown_by(("continuous",))
    short = {"hold_seconds": 0.5, "settle_seconds": 0.0}
    agent = SimpleNamespace(control=short)
    assert continuous.with_control(agent).kwargs == {**landing.kwargs, **short}
    assert continuous.with_control(object()) is continuous
    assert landing.with_control(agent) is landing
