"""The recipes of scripts/train_models.sh: each one's config is valid and starts from its
own trunk, the script trains exactly those, and the report reads a run's minutes, rates
and validation curve from its folder."""

import json
import re
from pathlib import Path

import pytest

from deckland.studies.recipes import (
    RECIPE_MODELS,
    plot_curves,
    recipe_record,
    recipes_markdown,
    validation_target,
)
from deckland.training.config import config_from

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("model", RECIPE_MODELS)
def test_each_recipe_is_a_valid_config_from_its_own_trunk(model):
    config = config_from("cpu", str(ROOT / "configs" / model / "recipe.toml"))
    assert config.init_trunk_from == f"runs/{model}/trunk.safetensors"
    assert config.init_from is None  # from nothing: no chain through another network
    # A centring net is a descent that ends at the hierarchy's centring height.
    assert config.task == ("descent" if model.startswith("centring-") else model.split("-")[0])
    if model.startswith("centring-"):
        from deckland.agents.hierarchy import HIERARCHY_SETTINGS

        # It ends where the hierarchy hands the descent over to the descent net.
        models = model.removeprefix("centring-")
        assert config.end_height == HIERARCHY_SETTINGS[models].detection_centres_above


EXPERIMENTS = sorted((ROOT / "configs" / "experiments").glob("*.toml"))


def test_the_experiments_folder_is_found():
    assert len(EXPERIMENTS) >= 5  # else the test below would check nothing


@pytest.mark.parametrize("path", EXPERIMENTS, ids=lambda p: p.stem)
def test_each_experiment_is_a_valid_config_on_a_trunk_of_its_task(path):
    # A typo in an experiment should fail here, not an hour into a session's pipeline.
    config = config_from("cpu", str(path))
    trunk = config.init_trunk_from
    assert trunk is not None and trunk.startswith("runs/") and trunk.endswith(".safetensors")
    assert config.task in trunk  # a trunk pre-trained on the frames of its own task


def test_the_script_trains_the_recipes_in_the_reports_order():
    script = (ROOT / "scripts" / "train_models.sh").read_text()
    listed = re.search(r"models=\(([a-z -]+)\)", script)[1].split()
    assert tuple(listed) == RECIPE_MODELS


def _fake_run(root: Path, model: str, evaluations, steps=900, seconds=300.0):
    """A run folder as train_models.sh leaves it, with the given (step, success, s)."""
    folder = root / model
    (folder / "run").mkdir(parents=True)
    (folder / "trunk.json").write_text(json.dumps({"seconds": 60.0, "held_out_accuracy": 0.8}))
    (folder / "run" / "config.json").write_text(
        json.dumps({"layout": "qlab", "textures": "train", "prefill": 200})
    )
    summary = {
        "steps": steps,
        "updates": 200,
        "pretrain_updates": 100,
        "wall_clock_s": seconds,
        "best_evaluation": max(s for _, s, _ in evaluations),
        "best_step": max(evaluations, key=lambda e: e[1])[0],
    }
    (folder / "run" / "summary.json").write_text(json.dumps(summary))
    rows = ["step,name,value"]
    for step, success, s in evaluations:
        rows += [f"{step},eval/success_rate,{success}", f"{step},eval/wall_clock_s,{s}"]
        rows.append(f"{step},charts/SPS,10")  # other scalars are ignored
    (folder / "run" / "scalars.csv").write_text("\n".join(rows) + "\n")


def test_the_record_counts_minutes_to_target_from_nothing(tmp_path):
    target = validation_target("descent-multi")
    curve = [(300, target - 0.1, 100.0), (600, target, 200.0), (900, target - 0.05, 300.0)]
    _fake_run(tmp_path, "descent-multi", curve)
    record = recipe_record("descent-multi", tmp_path)
    # The first evaluation at the target, with the trunk's minute before it.
    assert record["minutes_to_target"] == pytest.approx((60.0 + 200.0) / 60)
    assert record["last_third_mean"] == pytest.approx(((target) + (target - 0.05)) / 2)
    assert record["updates_per_run_second"] == pytest.approx(300 / 300.0)
    assert record["best_step"] == 600 and record["last"] == pytest.approx(target - 0.05)
    table = recipes_markdown([record])
    assert "| descent-multi | qlab | 900 | 300 | 1.0 + 5.0 |" in table
    assert "All 1 together: 6 min." in table


def test_a_run_that_never_reaches_its_target_says_so(tmp_path):
    _fake_run(tmp_path, "detection-multi", [(300, 0.5, 100.0), (600, 0.6, 200.0)], steps=600)
    record = recipe_record("detection-multi", tmp_path)
    assert record["minutes_to_target"] is None
    assert "not reached" in recipes_markdown([record])
    # The networks that are not shipped have no target.
    assert validation_target("detection-single") is None


def test_a_missing_run_names_the_command_that_makes_it(tmp_path):
    with pytest.raises(ValueError, match=r"bash scripts/train_models.sh descent-single"):
        recipe_record("descent-single", tmp_path)


def test_the_curves_plot_to_an_image(tmp_path):
    pytest.importorskip("matplotlib")
    _fake_run(tmp_path, "descent-multi", [(300, 0.5, 100.0), (600, 0.9, 200.0)], steps=600)
    path = plot_curves([recipe_record("descent-multi", tmp_path)], tmp_path / "curves.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_further_seed_lives_in_its_own_folder_under_the_recipe(tmp_path):
    from deckland.studies.recipes import recipe_folder

    assert recipe_folder("detection-multi", tmp_path) == tmp_path / "detection-multi"
    assert recipe_folder("detection-multi", tmp_path, 2) == tmp_path / "detection-multi/seed2"
    with pytest.raises(ValueError, match=r"SEEDS=3 bash scripts/train_models.sh detection-multi"):
        recipe_record("detection-multi", tmp_path, seed=2)


def test_an_evaluation_in_pre_training_counts_towards_the_target(tmp_path):
    target = validation_target("descent-multi")
    _fake_run(tmp_path, "descent-multi", [(300, target - 0.2, 150.0), (600, target, 250.0)])
    scalars = tmp_path / "descent-multi" / "run" / "scalars.csv"
    with scalars.open("a") as table:
        table.write(f"100,pretrain/eval_success_rate,{target}\n")
        table.write("100,pretrain/eval_wall_clock_s,90\n")
        table.write("100,pretrain/loss,0.3\n")
    record = recipe_record("descent-multi", tmp_path)
    # At the end of the pre-fill, before the agent's first step.
    assert record["curve"][0] == (200, target, 90.0)
    assert record["minutes_to_target"] == pytest.approx((60.0 + 90.0) / 60)


def test_a_target_reached_before_the_clock_was_logged_says_so(tmp_path):
    target = validation_target("descent-multi")
    _fake_run(tmp_path, "descent-multi", [(300, target - 0.2, 150.0), (600, target, 250.0)])
    with (tmp_path / "descent-multi" / "run" / "scalars.csv").open("a") as table:
        table.write(f"100,pretrain/eval_success_rate,{target}\n")  # no clock: an older run
    record = recipe_record("descent-multi", tmp_path)
    assert record["reached_target"] and record["minutes_to_target"] is None
    assert "reached, clock not logged" in recipes_markdown([record])
