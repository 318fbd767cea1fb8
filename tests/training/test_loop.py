"""The training loop: train → export → load → evaluate, the best evaluated weights as the
model, same seed same weights, DQfD pre-training, and (slow) learning a trivial case."""

import json

import pytest

torch = pytest.importorskip("torch", reason="training needs the 'learn' extra")

from deckland.agents.dqn import DQNAgent  # noqa: E402
from deckland.agents.serialization import load_network  # noqa: E402
from deckland.envs.tasks import TASKS  # noqa: E402
from deckland.evaluation import evaluate  # noqa: E402
from deckland.training.config import config_from  # noqa: E402
from deckland.training.loop import train  # noqa: E402

from .runs import parameters, tiny  # noqa: E402


@pytest.mark.parametrize("task", ["detection", "descent", "landing"])
def test_train_save_load_evaluate(tmp_path, task):
    config = tiny(task)
    state = train(config, tmp_path, progress=False)
    assert state.step >= config.steps and state.updates > 0
    network = load_network(tmp_path / "model.safetensors", n_actions=TASKS[task].n_actions)
    result = evaluate(DQNAgent(network, task), config.env_id, 2, progress=False, textures="single")
    assert 0.0 <= result["success_rate"] <= 1.0
    assert (tmp_path / "scalars.csv").read_text().startswith("step,name,value")


def test_model_is_the_best_evaluated_weights(tmp_path):
    state = train(tiny(steps=48, eval_every=16, eval_episodes=1), tmp_path, progress=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["model"] == "best.safetensors" and 0 < summary["best_step"] <= state.step
    model, best = tmp_path / "model.safetensors", tmp_path / "best.safetensors"
    assert model.read_bytes() == best.read_bytes()
    assert (tmp_path / "last.safetensors").is_file()
    evaluations = [
        line
        for line in (tmp_path / "scalars.csv").read_text().splitlines()
        if "eval/success_rate" in line
    ]
    assert len(evaluations) == 2  # at steps 32 and 48: none in the pre-fill (16 steps)
    # Without evaluations the last weights are the model.
    train(tiny(steps=24), tmp_path / "none", progress=False)
    model, last = tmp_path / "none/model.safetensors", tmp_path / "none/last.safetensors"
    assert model.read_bytes() == last.read_bytes()


def test_same_seed_same_parameters(tmp_path):
    a = train(tiny(steps=24), tmp_path / "a", progress=False)
    b = train(tiny(steps=24), tmp_path / "b", progress=False)
    c = train(tiny(steps=24, seed=1), tmp_path / "c", progress=False)
    assert all(torch.equal(x, y) for x, y in zip(parameters(a), parameters(b), strict=True))
    assert not all(torch.equal(x, y) for x, y in zip(parameters(a), parameters(c), strict=True))


def test_pretraining_learns_from_the_prefill_before_acting(tmp_path):
    """DQfD pre-training: after the expert pre-fill, `pretrain_updates` updates happen
    before the first greedy step; the replay then holds only the pre-fill."""
    from deckland.training import loop as train_module

    seen = []
    original = train_module._pretrain

    def spy(state, *args):
        seen.append((state.step, len(state.replay)))
        original(state, *args)

    train_module._pretrain = spy
    try:
        state = train(tiny(steps=24, pretrain_updates=5), tmp_path, progress=False)
    finally:
        train_module._pretrain = original
    assert seen == [(16, seen[0][1])] and 0 < seen[0][1] <= 16
    assert state.pretrained == 5 and state.updates == (24 - 16) // 4
    logged = (tmp_path / "scalars.csv").read_text()
    assert "pretrain/eval_success_rate" in logged  # the pre-trained policy is a candidate
    with pytest.raises(ValueError, match="prefill_policy"):
        tiny(pretrain_updates=5, prefill_policy="random")


@pytest.mark.slow
def test_learns_a_trivial_case(tmp_path):
    """From a 2 m start square every trigger succeeds: plain DQN (no expert, no auxiliary
    loss, the thesis's RMSProp) finds that out from random exploration alone."""
    config = config_from(
        "thesis",
        steps=3_000,
        num_envs=8,
        prefill=500,
        epsilon_decay_steps=1_500,
        # γ 0.9: triggering now is worth 1, after one more move 0.89. With the thesis's
        # 0.99 the gap is 0.02 and the greedy choice flips with every few updates
        # (measured here: 0.8 after 3k steps, 0.5 after 6k).
        gamma=0.9,
        target_sync=500,
        eval_every=10**9,
        checkpoint_every=10**9,
        textures="single",
        start_box=2.0,
        replay_capacities=(2000, 2000, 8000),
        torch_threads=2,
    )
    state = train(config, tmp_path, progress=False)
    result = evaluate(
        DQNAgent(state.learner.online, "detection"),
        config.env_id,
        20,
        progress=False,
        textures="single",
        start_box=2.0,
    )
    assert result["success_rate"] >= 0.9, result


def test_a_descents_end_reaches_the_runs_evaluations(tmp_path, monkeypatch):
    """The evaluation that picks the model flies the same stage as training: a descent
    that ends at 12 m is scored at 12 m, not on the task's own 1.5 m end."""
    import deckland.training.loop as loop

    seen = []

    def recorded(*args, **kwargs):
        seen.append(kwargs)
        return {"success_rate": 0.0}

    monkeypatch.setattr(loop, "evaluate", recorded)
    config = tiny(
        "descent", steps=32, eval_every=16, eval_episodes=1, end_height=12.0, end_zone=1.5
    )
    train(config, tmp_path, progress=False)
    assert seen and all((k["end_height"], k["end_zone"]) == (12.0, 1.5) for k in seen)
