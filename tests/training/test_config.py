"""Training settings: presets and TOML files, texture weights, start box and time-outs
reaching the run."""

import numpy as np
import pytest

pytest.importorskip("torch", reason="training needs the 'learn' extra")

from deckland.sim.texture_sets import texture_names  # noqa: E402
from deckland.training.config import TrainConfig, config_from  # noqa: E402
from deckland.training.state import new_state, stored_done  # noqa: E402

from .runs import tiny  # noqa: E402


def test_start_box_reaches_the_training_envs():
    state = new_state(tiny(start_box=2.0, num_envs=16))
    # Body-frame offsets of the first observations: within the 2 m square (half-diagonal 1.42).
    assert np.all(np.hypot(*state.pad_offset.T) <= 1.42)
    wide = new_state(tiny(num_envs=16))
    assert np.hypot(*wide.pad_offset.T).max() > 1.5


def test_a_descents_end_reaches_the_training_envs_and_only_the_descent_takes_one():
    config = tiny(task="descent", end_height=12.0, end_zone=1.5)
    core = new_state(config).envs.core
    assert (core.end_height, core.end_zone) == (12.0, 1.5)
    assert config.task_kwargs() == {"end_height": 12.0, "end_zone": 1.5}
    assert new_state(tiny(task="descent")).envs.core.end_height == 1.5
    with pytest.raises(
        ValueError, match='end_height is the descent task.s; remove it or set task = "descent"'
    ):
        tiny(end_height=12.0)


def test_the_sea_worlds_wind_aerodynamics_and_camera_reach_training_and_its_evaluation():
    config = tiny(wind=3.0, camera_tier="real")
    world = new_state(config).envs.core.world
    assert world.camera_tier is not None and world.vehicles.wind_config.speed == 3.0
    assert world.vehicles.aerodynamics
    assert config.world_kwargs() == {"wind": 3.0, "camera_tier": "real"}
    calm = new_state(tiny()).envs.core.world
    assert calm.camera_tier is None and not calm.vehicles.aerodynamics
    assert tiny().world_kwargs() == {}
    with pytest.raises(ValueError, match="wind"):
        tiny(wind=-1.0)
    with pytest.raises(ValueError, match="camera_tier"):
        tiny(camera_tier="fancy")


def test_the_dense_width_reaches_every_network_of_the_run():
    learner = new_state(tiny(hidden=24, average_decay=0.5)).learner
    for network in (learner.online, learner.target, learner.average):
        assert network.head[1].out_features == network.head[3].in_features == 24
    assert learner.offset_head.in_features == 24


def test_a_run_from_a_narrower_model_starts_wider_with_its_q_values(tmp_path):
    """A pruned model fine-tunes at the run's width: its units come first, the new ones
    have no say in the Q-values until they learn; a narrower run is told which width."""
    import torch

    from deckland.agents.dqn import QNetwork
    from deckland.agents.serialization import export_model
    from deckland.agents.zoo import load_model

    torch.manual_seed(3)
    source = QNetwork(5, hidden=24)
    with torch.no_grad():  # biases start at 0: make them count
        source.head[1].bias.uniform_(-0.1, 0.1)
        source.head[3].bias.uniform_(-1, 1)
    narrow = export_model(source, "detection", tmp_path / "narrow.safetensors")
    frames = torch.randint(0, 256, (6, 4, 84, 84), dtype=torch.uint8)
    with torch.no_grad():
        expected = load_model(str(narrow)).network(frames)
    learner = new_state(tiny(init_from=str(narrow), average_decay=0.5)).learner
    for network in (learner.online, learner.target, learner.average):
        assert network.hidden == 512
        with torch.no_grad():
            assert torch.allclose(network(frames), expected, atol=1e-5)
        assert network.head[3].weight[:, 24:].abs().sum() == 0
        assert network.head[1].weight[24:].abs().sum() > 0  # the new units can learn
    with pytest.raises(ValueError, match="dense layer 24 wide and this run 16: set hidden = 24"):
        new_state(tiny(init_from=str(narrow), hidden=16))
    with pytest.raises(ValueError, match="init_from=.* has input_norm 'unit'.*set the model's"):
        new_state(tiny(init_from=str(narrow), input_norm="frame"))


def test_time_outs_bootstrap_unless_configured_terminal():
    thesis, finite = TrainConfig(), TrainConfig(terminal_timeouts=True)
    assert stored_done(thesis, True, False) and stored_done(finite, True, False)
    assert not stored_done(thesis, False, True)  # a time-out bootstraps (the thesis)
    assert stored_done(finite, False, True)
    assert not stored_done(finite, False, False)


def test_texture_weights_repeat_names_in_rounds_of_the_set_order(tmp_path):
    """texture_weights k: a name is drawn k times as often. training_textures() is the set,
    then round r (r = 1, 2, …) adds the names of weight > r in the set's order."""
    train = texture_names("train")
    assert len(train) == 70
    config = TrainConfig(textures="train", texture_weights={"sand-4": 3, "brick-1": 2})
    assert list(config.training_textures()) == [*train, "brick-1", "sand-4", "sand-4"]
    assert TrainConfig(textures="train").training_textures() == "train"
    # From a TOML table, as a stage file under configs/ gives it.
    toml = tmp_path / "weighted.toml"
    toml.write_text('textures = "train"\n\n[texture_weights]\nsand-4 = 3\nbrick-1 = 2\n')
    assert config_from("cpu", str(toml)).training_textures() == config.training_textures()
    for weights, named in (
        ({"sand-4": 0}, "sand-4"),
        ({"brick-1": 2, "sand-4": 1.5}, "sand-4"),
        ({"sand-4": 2, "asphalt-11": 2}, "asphalt-11"),  # a test texture, not in the set
    ):
        with pytest.raises(ValueError, match=named):
            TrainConfig(textures="train", texture_weights=weights)


def test_config_from_takes_the_task_from_toml_or_requires_one(tmp_path):
    """``deckland train`` may leave the task to the config file, but one of them names it."""
    toml = tmp_path / "descent.toml"
    toml.write_text('task = "descent"\nsteps = 100\n')
    config = config_from("cpu", str(toml), task_required=True)
    assert (config.task, config.steps) == ("descent", 100)
    assert config_from("cpu", str(toml), task="descent", task_required=True).task == "descent"
    untasked = tmp_path / "untasked.toml"
    untasked.write_text("steps = 100\n")
    with pytest.raises(ValueError, match="name the task"):
        config_from("cpu", str(untasked), task_required=True)
    assert config_from("cpu", str(untasked)).task == "detection"  # the library's default
    with pytest.raises(ValueError, match="unknown config keys"):
        config_from("cpu", task="detection", stepz=3)
    with pytest.raises(ValueError, match="unknown preset"):
        config_from("gpu")


def test_the_task_of_a_config_file_picks_the_presets_task_settings(tmp_path):
    """The thesis's descent settings follow the task wherever it is named; a command line
    that names another task than its config file is refused."""
    toml = tmp_path / "descent.toml"
    toml.write_text('task = "descent"\n')
    from_file = config_from("thesis", str(toml))
    named = config_from("thesis", task="descent")
    assert (from_file.target_sync, from_file.descend_bias) == (30_000, 0.5)
    assert (named.target_sync, named.descend_bias) == (30_000, 0.5)
    with pytest.raises(ValueError, match="leave the task out"):
        config_from("cpu", str(toml), task="detection")


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ('steps = "many"', "bad.toml: steps = 'many' must be a whole number, like its default"),
        ('lr = "fast"', "bad.toml: lr = 'fast' must be a number, like its default"),
        ('eval_textures = "nope"', "bad.toml: eval_textures: unknown texture 'nope'"),
        ("texture_weights = 3", "bad.toml.*must be a table"),
        ('texture_weights = ["sand-4"]', "must be a table"),
        ('texture_weights = {"sand-4" = true}', "whole numbers"),
        ("lr = nan", "finite"),
        ("hidden = 0", "bad.toml.*hidden=0 must be >= 1"),
        ("steps = [", "not valid TOML"),
    ],
)
def test_a_bad_config_file_is_one_clear_error(tmp_path, line, message):
    toml = tmp_path / "bad.toml"
    toml.write_text(f'task = "detection"\n{line}\n')
    with pytest.raises(ValueError, match=message):
        config_from("cpu", str(toml))


def test_training_on_validation_grounds_is_refused():
    from deckland.training.config import config_from

    for textures in (
        "wide-validation",
        "wide-unseen",
        ["wide-3", "wide-1000004"],
        "wide-sea-validation",
        "water-validation",
        ["water-3", "water-45"],
    ):
        with pytest.raises(ValueError, match="is a validation ground, which training never draws"):
            config_from("cpu", None, task="detection", textures=textures)
    # Evaluating on them is what they are for.
    config_from("cpu", None, task="detection", textures="wide-train", eval_textures="wide-unseen")
    config_from(
        "cpu", None, task="descent", textures="wide-sea-train", eval_textures="water-validation"
    )
