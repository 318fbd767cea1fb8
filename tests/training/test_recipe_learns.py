"""(slow) A recipe of scripts/train_models.sh, shortened, still learns from nothing: the
trunk pre-trained on labelled frames, DQfD on the expert's demonstrations, a few
thousand steps of DQN. It fails when any of them stops learning, because the shortened
run has no slack: a random head scores near 0."""

import pytest

pytest.importorskip("torch", reason="training needs the 'learn' extra")

from pathlib import Path  # noqa: E402

from deckland.agents.dqn import DQNAgent  # noqa: E402
from deckland.agents.serialization import load_network  # noqa: E402
from deckland.evaluation import evaluate  # noqa: E402
from deckland.training.config import VALIDATION_SEED, config_from  # noqa: E402
from deckland.training.loop import train  # noqa: E402
from deckland.training.trunk import pretrain_trunk  # noqa: E402

RECIPE = Path(__file__).resolve().parents[2] / "configs" / "descent-single" / "recipe.toml"


@pytest.mark.slow
def test_the_descent_recipe_shortened_learns_from_nothing(tmp_path):
    trunk = tmp_path / "trunk.safetensors"
    config = config_from(
        "cpu",
        str(RECIPE),
        init_trunk_from=str(trunk),
        prefill=6_000,
        pretrain_updates=600,
        steps=8_000,
        eval_every=10**9,
        checkpoint_every=10**9,
    )
    pretrain_trunk(config, trunk, frames=4_000, updates=400, progress=False)
    train(config, tmp_path / "run", progress=False)
    network = load_network(tmp_path / "run" / "model.safetensors")
    result = evaluate(
        DQNAgent(network, "descent"),
        config.env_id,
        40,
        seed=VALIDATION_SEED,
        progress=False,
        textures="single",
    )
    assert result["success_rate"] >= 0.7, result
