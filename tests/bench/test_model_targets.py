"""``bench-models`` gives no verdict on its targets from a handful of episodes."""

import pytest

from deckland.bench import model_targets
from deckland.bench.model_targets import (
    MODEL_TESTS,
    ONE_SIDED_95,
    TOO_FEW,
    episodes_to_judge,
    evaluate_models,
    markdown,
)
from deckland.evaluation import wilson_interval


@pytest.fixture
def perfect_models(monkeypatch):
    """Every model succeeds in every episode (no model is loaded, no episode flown)."""

    def evaluate(agent, env_id, episodes, seed=0, progress=True, **kwargs):
        return {
            "episodes": episodes,
            "success_rate": 1.0,
            "success_ci95": list(wilson_interval(episodes, episodes)),
            "std_across_textures": 0.0,
            "mean_steps_to_success": 3.0,
            "off_target_ends": 0,
        }

    monkeypatch.setattr(model_targets, "load_model", lambda name: None)
    monkeypatch.setattr(model_targets, "evaluate", evaluate)


def test_three_perfect_episodes_are_too_few_to_judge_a_target(perfect_models):
    rows = evaluate_models(["detection-multi", "descent-marine"], episodes=3, progress=False)
    assert [row["met"] for row in rows] == [None, None]
    text = markdown(rows, 3)
    assert "| yes |" not in text and "| no |" not in text
    assert f"{TOO_FEW} (needs 52 per test)" in text  # detection-multi: target 0.95
    assert f"{TOO_FEW} (needs 25 per test)" in text  # descent-marine: per-test target 0.90


def test_the_default_hundred_episodes_judge_every_shipped_model(perfect_models):
    rows = evaluate_models(episodes=100, progress=False)
    assert [row["met"] for row in rows] == [True] * len(MODEL_TESTS)
    assert TOO_FEW not in markdown(rows, 100)
    assert all(row["episodes_needed"] <= 100 for row in rows)


@pytest.mark.parametrize("target, needed", [(0.97, 88), (0.95, 52), (0.92, 32), (0.90, 25)])
def test_episodes_to_judge_is_where_a_clean_run_first_shows_the_target_met(target, needed):
    assert episodes_to_judge(target) == needed
    assert wilson_interval(needed, needed, z=ONE_SIDED_95)[0] >= target
    assert wilson_interval(needed - 1, needed - 1, z=ONE_SIDED_95)[0] < target


def test_bench_models_refuses_a_bad_episode_count(perfect_models):
    with pytest.raises(ValueError, match="--episodes must be >= 1, got 0"):
        evaluate_models(["detection-multi"], episodes=0, progress=False)


def test_a_candidate_plays_as_the_shipped_model_it_would_replace(tmp_path):
    pytest.importorskip("torch", reason="models need the 'learn' extra")
    import shutil

    from deckland.agents.zoo import load_model, model_path
    from deckland.bench.model_targets import candidate_agent

    run = tmp_path / "detection-multi" / "run"
    run.mkdir(parents=True)
    shutil.copy(model_path("detection-multi"), run / "model.safetensors")
    agent = candidate_agent("detection-multi", str(tmp_path / "{model}/run/model.safetensors"))
    shipped = load_model("detection-multi")
    assert agent.symmetry == shipped.symmetry != "none"
    assert agent.final_margin == shipped.final_margin > 0
    with pytest.raises(ValueError, match=r"bash scripts/train_models.sh descent-multi"):
        candidate_agent("descent-multi", str(tmp_path / "{model}/run/model.safetensors"))
