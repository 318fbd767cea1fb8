"""The model zoo: shipped models load by name, with their checksums, sizes, settings and task."""

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="the learning agents need PyTorch")

import deckland  # noqa: E402
from deckland.agents import zoo  # noqa: E402
from deckland.agents.dqn import QNetwork  # noqa: E402
from deckland.agents.serialization import export_model  # noqa: E402
from deckland.envs.tasks import TASKS  # noqa: E402
from deckland.training import ship  # noqa: E402

EXPECTED = ("descent-marine", "descent-multi", "detection-marine", "detection-multi")


@pytest.fixture
def model_dir(tmp_path, monkeypatch):
    """A temporary model folder in place of the package's, for the zoo that reads it and
    for ``register``, which writes it through the zoo."""
    monkeypatch.setattr(zoo, "MODEL_DIR", tmp_path)
    monkeypatch.setattr(zoo, "REGISTRY", tmp_path / "MODELS.json")
    return tmp_path


def test_registered_model_loads_by_name_and_acts(model_dir, tmp_path):
    export_model(QNetwork(5), "descent", tmp_path / "model.safetensors")
    ship.register("descent-test", tmp_path, {"steps": 1})
    agent = deckland.load_model("descent-test")
    assert agent.task == "descent" and agent.env_id == TASKS["descent"].env_id
    action = agent.act(np.zeros((4, 84, 84), np.uint8))
    assert 0 <= action < TASKS["descent"].n_actions


def test_a_shipped_models_margin_and_symmetry_reach_its_agent(model_dir, tmp_path):
    """The registry's final_margin and symmetry (chosen on validation) are applied when the
    model is loaded by name; the same file loaded by path plays the net alone, greedy."""
    export_model(QNetwork(5), "detection", tmp_path / "model.safetensors")
    notes = {"final_margin": 0.3, "symmetry": "dihedral"}
    target = ship.register("detection-test", tmp_path, notes)
    by_name = deckland.load_model("detection-test")
    assert (by_name.final_margin, by_name.symmetry) == (0.3, "dihedral")
    by_path = deckland.load_model(str(target))
    assert (by_path.final_margin, by_path.symmetry) == (0.0, "none")


def test_tampered_or_unknown_models_are_refused(model_dir, tmp_path):
    export_model(QNetwork(5), "detection", tmp_path / "model.safetensors")
    target = ship.register("detection-test", tmp_path)
    data = bytearray(target.read_bytes())
    data[-10] ^= 0xFF
    target.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="fails its checksum"):
        deckland.load_model("detection-test")
    with pytest.raises(ValueError, match="unknown model|neither a shipped model"):
        deckland.load_model("detection-nonexistent")
    target.unlink()
    with pytest.raises(ValueError, match="missing"):
        zoo.model_path("detection-test")


def test_the_four_shipped_models_load_play_their_task_and_stay_small():
    shipped = zoo.registry()
    assert set(EXPECTED) <= set(shipped), f"shipped: {sorted(shipped)}"
    total = sum((zoo.MODEL_DIR / shipped[name]["file"]).stat().st_size for name in shipped)
    assert total < 40 * 2**20
    for name in EXPECTED:
        agent = deckland.load_model(name)
        assert agent.task == name.split("-")[0]
        assert shipped[name]["steps"] > 0 and shipped[name]["wall_clock_s"] > 0


def test_the_shipped_ppo_policy_flies_the_continuous_landing():
    """ppo-marine, the continuous baseline, ships as an fp16 policy file with its checksum
    and plays the continuous landing's set-points from the sensors evaluation hands it."""
    pytest.importorskip("stable_baselines3")
    import gymnasium as gym
    import numpy as np

    from deckland.envs.base import agent_view

    agent = deckland.load_model("ppo-marine")
    assert agent.task == "continuous" and agent.env_id == TASKS["continuous"].env_id
    env = gym.make(agent.env_id, textures="water-train", platform="usv-sea-state-3")
    obs, info = env.reset(seed=1)
    agent.observe(agent_view(info, agent))
    action = agent.act(obs)
    assert action.shape == (4,) and np.all(np.abs(action) <= 1)
    assert zoo.registry()["ppo-marine"]["wall_clock_s"] > 0
    # It learnt on the env's own 2-s step, so a short-step env is refused before it flies.
    from deckland.evaluation import run_episode

    assert agent.control == {"hold_seconds": 2.0, "settle_seconds": 2.0}
    short = gym.make(agent.env_id, textures="water-train", hold_seconds=0.5, settle_seconds=0)
    with pytest.raises(ValueError, match="flies steps of hold_seconds=2, settle_seconds=2"):
        run_episode(agent, short, seed=0)
    # Only a set-point model has a step to name.
    from types import SimpleNamespace

    from gymnasium import spaces

    from deckland.agents.sb3 import SB3Agent

    discrete = SimpleNamespace(action_space=spaces.Discrete(7))
    assert not hasattr(SB3Agent(discrete), "control")
    with pytest.raises(ValueError, match="control= is the continuous landing's step"):
        SB3Agent(discrete, control={"hold_seconds": 0.5, "settle_seconds": 0.0})
