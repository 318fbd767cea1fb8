"""``deckland train-sb3``: PPO on the continuous landing, its resume and its agent."""

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import deckland  # noqa: F401  (registers the envs)
from deckland.agents.sb3 import (
    HEAVE_SCALE,
    PROFILE_BINS,
    PROFILE_FEATURES,
    SENSOR_FEATURES,
    SB3Agent,
    deck_profile,
    readings_features,
    sensor_features,
)
from deckland.envs.tasks import TASKS

sb3 = pytest.importorskip("stable_baselines3", reason="stable-baselines3 is not installed")
torch = pytest.importorskip("torch")

from deckland.training import sb3 as training  # noqa: E402

CONTINUOUS = TASKS["continuous"].env_id
TINY = dict(
    steps=192,
    num_envs=2,
    demonstrations=40,
    clone_updates=3,
    clone_batch=16,
    n_steps=32,
    batch_size=32,
    n_epochs=1,
    eval_every=64,
    checkpoint_every=64,
    eval_episodes=1,
    eval_sea_states=(3,),
    eval_winds=(0.0,),
    torch_threads=1,
)


def _weights(path) -> list[np.ndarray]:
    model = sb3.PPO.load(path, device="cpu")
    return [p.detach().numpy().copy() for p in model.policy.parameters()]


def test_the_run_flies_in_the_sea_tests_world():
    """Training and its evaluation fly each sea test's own world (camera, gimbal, drag,
    range finder rate), on the training waters."""
    from deckland.bench.suites import SUITES

    config = training.SB3Config()
    for test in SUITES["sea-landing"]:
        state = int(test.kwargs["platform"].rsplit("-", 1)[1])
        world = config.world(sea_state=state, wind=test.kwargs["wind"])
        assert world == {**test.kwargs, "textures": "water-train"}


def test_sensor_features_are_finite_and_mark_a_missing_echo():
    history = np.array([[[0.0, 2.0, 0.1], [0.1, np.inf, -0.2]]])
    features = sensor_features([np.inf], [7.0], history)
    assert features.shape == (1, SENSOR_FEATURES) and np.all(np.isfinite(features))
    assert features[0, 0] == 0.0 and features[0, 1] == 0.0  # no echo now: flag and range 0
    assert features[0, 2] == pytest.approx(7.0 / 20.0)
    # The history's last two rows come last: an echo at 2 m, then none.
    assert features[0, -6:].tolist() == pytest.approx([1.0, 2.0 / 6.0, 0.2, 0.0, 0.0, -0.4])


def _descent_over_heaving_deck(rows=80):
    """A history at 10 Hz, its clock summed from 0.01-s physics steps, of a drone
    descending at about 0.5 m/s from 10 m over a deck heaving 0.6 m with an 8-s period;
    and the deck's height relative to the drone's last one at each reading."""
    times = np.cumsum(np.full(10 * rows, 0.01))[9::10]
    drone = 10.0 - 0.5 * times + 0.2 * np.sin(times)
    climb = -0.5 + 0.2 * np.cos(times)
    deck = 0.6 * np.sin(2 * np.pi * times / 8.0)
    history = np.column_stack([times, drone - deck, climb])
    return history, deck - drone[-1]


def _bin_means(deck_heights, bins=PROFILE_BINS):
    """Means of five readings at a time, the newest first, scaled as the profile is."""
    newest_first = deck_heights[::-1]
    return [newest_first[5 * b : 5 * b + 5].mean() / HEAVE_SCALE for b in range(bins)]


def test_the_deck_profile_follows_the_deck_while_the_drone_descends():
    """The profile's bins hold the deck's mean height over each half second, five readings
    each, newest first, relative to the drone's height now: the drone's own changing
    descent is reckoned out (the trapezoid rule, to a few millimetres over 8 s)."""
    history, deck = _descent_over_heaving_deck()
    short, short_deck = _descent_over_heaving_deck(rows=12)
    empty = np.broadcast_to((-np.inf, np.inf, 0.0), (68, 3))
    profiles = deck_profile(np.stack([history, np.concatenate([empty, short])]))
    assert profiles.shape == (2, PROFILE_FEATURES) and profiles.dtype == np.float32
    assert np.all(profiles[0, :PROFILE_BINS] == 1.0)
    np.testing.assert_allclose(profiles[0, PROFILE_BINS:], _bin_means(deck), atol=2e-3)
    # A drone with 1.2 s of readings: two full bins, a third of two readings, none after.
    assert profiles[1, :PROFILE_BINS].tolist() == [1.0] * 3 + [0.0] * 13
    expected = [*_bin_means(short_deck, 2), short_deck[:2].mean() / HEAVE_SCALE] + [0.0] * 13
    np.testing.assert_allclose(profiles[1, PROFILE_BINS:], expected, atol=2e-3)


def test_the_deck_profile_leaves_out_missing_echoes_and_what_it_cannot_reckon():
    """A bin without an echo is flagged empty (height 0); readings before a gap of more
    than half a second, or before a vertical speed that is not a number, which dead
    reckoning cannot cross, are left out, and every entry stays finite."""
    history, deck = _descent_over_heaving_deck()
    history[-10:-5, 1] = np.inf  # the second-newest bin: no echo
    profile = deck_profile(history[None])[0]
    assert profile[1] == 0.0 and profile[PROFILE_BINS + 1] == 0.0
    assert profile[PROFILE_BINS] == pytest.approx(_bin_means(deck)[0], abs=2e-3)
    gapped, _ = _descent_over_heaving_deck()
    gapped[:40, 0] -= 2.0  # two seconds between the 40th and 41st readings
    unknown, _ = _descent_over_heaving_deck()
    unknown[39, 2] = np.nan
    for broken in (gapped, unknown):
        profile = deck_profile(broken[None])[0]
        assert profile[:PROFILE_BINS].tolist() == [1.0] * 8 + [0.0] * 8
        assert np.all(np.isfinite(profile))
    empty = np.broadcast_to((-np.inf, np.inf, 0.0), (80, 3))
    assert not np.any(deck_profile(empty[None]))


def test_a_killed_run_resumes_exactly(tmp_path, monkeypatch):
    """A run stopped by a signal after its first checkpoint and resumed ends with the same
    weights as a run that was never stopped (its DAgger round included)."""
    config = training.SB3Config(**{**TINY, "dagger_rounds": 1, "dagger_steps": 40})
    training.train_sb3(config, tmp_path / "whole", progress=False)

    real_evaluate = training.evaluate_policy
    requested_list = []

    def evaluate_then_signal(model, cfg):
        score = real_evaluate(model, cfg)
        if model.num_timesteps >= 64:
            requested_list.append("SIGTERM")  # as the signal handler does
        return score

    class Requests:
        def __enter__(self):
            return requested_list

        def __exit__(self, *error):
            return False

    monkeypatch.setattr(training, "evaluate_policy", evaluate_then_signal)
    monkeypatch.setattr(training, "_stop_requests", Requests)
    with pytest.raises(deckland.files.Interrupted, match="--resume"):
        training.train_sb3(config, tmp_path / "killed", progress=False)
    assert not (tmp_path / "killed" / training.LAST).exists()
    monkeypatch.undo()
    with pytest.raises(ValueError, match="holds a run; use --resume"):
        training.train_sb3(config, tmp_path / "killed", progress=False)
    summary = training.train_sb3(config, tmp_path / "killed", resume=True, progress=False)
    assert summary["steps"] == config.steps
    whole = _weights(tmp_path / "whole" / training.LAST)
    resumed = _weights(tmp_path / "killed" / training.LAST)
    assert all(np.array_equal(a, b) for a, b in zip(whole, resumed, strict=True))
    # The scalars too: none dropped or written twice across the stop.
    scalars = [(tmp_path / run / "scalars.csv").read_text() for run in ("whole", "killed")]
    assert scalars[0] == scalars[1]


def test_resume_refuses_other_settings_and_a_corrupt_checkpoint(tmp_path):
    config = training.SB3Config(**{**TINY, "steps": 64})
    training.train_sb3(config, tmp_path, progress=False)
    other = training.SB3Config(**{**TINY, "steps": 64, "lr": 1e-3})
    with pytest.raises(ValueError, match=r"other settings \(lr\)"):
        training.train_sb3(other, tmp_path, resume=True, progress=False)
    (tmp_path / training.SUMMARY).unlink()  # as a run killed before its end
    (tmp_path / training.CHECKPOINT / "state.pkl").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="unreadable.*--force"):
        training.train_sb3(config, tmp_path, resume=True, progress=False)


OTHER_VALUES = {"dagger_rounds": 2, "dagger_steps": 64, "climb_outside": 0.6,
                "climb_ceiling": 12.0, "descent_cone": 0.2, "land_within": 0.3,
                "recentre_below": 1.5, "heave_timed": True, "retimed_weight": 4.0,
                "deck_profile": True}  # fmt: skip


@pytest.mark.parametrize("setting", sorted(training.SETTINGS_ADDED))
def test_a_run_from_before_a_new_setting_resumes(tmp_path, setting):
    """A run whose config.json predates a setting ran with the value it had when it was
    added (SETTINGS_ADDED): it resumes from its checkpoint under that value and is refused
    under another."""
    config = training.SB3Config(**{**TINY, "steps": 64})
    training.train_sb3(config, tmp_path, progress=False)
    saved = json.loads((tmp_path / training.CONFIG).read_text())
    del saved[setting]
    (tmp_path / training.CONFIG).write_text(json.dumps(saved))
    (tmp_path / training.SUMMARY).unlink()  # as a run killed before its end
    assert training.train_sb3(config, tmp_path, resume=True, progress=False)["steps"] == 64
    needs = {"heave_timed": True} if setting == "retimed_weight" else {}
    other = training.SB3Config(**{**TINY, "steps": 64, **needs, setting: OTHER_VALUES[setting]})
    with pytest.raises(ValueError, match=rf"other settings \([^)]*\b{setting}\b"):
        training.train_sb3(other, tmp_path, resume=True, progress=False)


def test_a_dagger_round_labels_the_policys_own_flights(tmp_path):
    """A DAgger round flies the policy, not the expert, and labels what it reaches with the
    expert's set-points: a policy that only flies forward leaves the pad behind, so the
    labels turn it back and climb, which the expert's own centred flights never ask."""

    class Forward:
        def predict(self, obs, deterministic=True):
            actions = np.zeros((len(obs[training.SENSORS]), 4), np.float32)
            actions[:, 0] = 1.0
            return actions, None

    settings = {"demonstrations": 160, "dagger_steps": 160, "climb_outside": 0.6}
    config = training.SB3Config(**{**TINY, **settings, "demonstration_noise": 0.0})
    expert, expert_landed = training.demonstrations(config, False)
    flown, flown_landed = training.demonstrations(config, False, Forward(), dagger_round=1)
    assert len(flown["actions"]) >= 160 and flown_landed == 0.0
    assert np.mean(flown["actions"][:, 2] == 1.0) > 0.5
    assert np.mean(expert["actions"][:, 2] == 1.0) < 0.1 and expert_landed > 0.5
    assert np.mean(flown["actions"][:, 0] < 0) > 0.5  # most labels turn it back

    # A wider descent cone and a narrower landing zone reach the labels: more of the
    # expert's own descend with the one, fewer with the other.
    def share(label, **changed):
        config = training.SB3Config(**{**TINY, **settings, "demonstration_noise": 0.0, **changed})
        return np.mean(training.demonstrations(config, False)[0]["actions"][:, 2] == label)

    default = np.mean(expert["actions"][:, 2] == -1.0)
    assert share(-1.0, descent_cone=0.3) > default > share(-1.0, land_within=0.1)
    # And a climb to re-centre near the deck: more of them climb.
    assert share(1.0, land_within=0.1, recentre_below=1.5) > share(1.0, land_within=0.1)
    # And the labels timed to the heave: over a sea-state-5 deck some of the expert's hovers
    # near it turn to climbs, where the deck would meet them.
    rough = {"sea_state": 5, "land_within": 0.1}
    assert share(1.0, heave_timed=True, **rough) > share(1.0, **rough)
    # The demonstrations mark the labels that the timing changed, and only those.
    timed = training.SB3Config(**{**TINY, **settings, **rough, "heave_timed": True})
    data = training.demonstrations(timed, False)[0]
    assert 0 < data[training.RETIMED].sum() < len(data[training.RETIMED])
    untimed = training.SB3Config(**{**TINY, **settings, **rough})
    assert not training.demonstrations(untimed, False)[0][training.RETIMED].any()


def test_bad_settings_are_refused_in_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("lr = nan\n")
    with pytest.raises(ValueError, match="lr must be a finite number"):
        training.config_from_file(str(bad))
    bad.write_text("learning_rate = 1e-4\n")
    with pytest.raises(ValueError, match=r"unknown config keys \['learning_rate'\]"):
        training.config_from_file(str(bad))
    with pytest.raises(ValueError, match="sea state 7"):
        training.SB3Config(sea_state=7)
    with pytest.raises(ValueError, match="set demonstrations too"):
        training.SB3Config(dagger_rounds=2, demonstrations=0)
    with pytest.raises(ValueError, match="dagger_steps"):
        training.SB3Config(dagger_rounds=2, dagger_steps=0)
    with pytest.raises(ValueError, match="descent_cone"):
        training.SB3Config(descent_cone=0.0)
    with pytest.raises(ValueError, match="below climb_outside"):
        training.SB3Config(descent_cone=0.6, climb_outside=0.6)
    with pytest.raises(ValueError, match="below the pad's half-side"):
        training.SB3Config(land_within=0.8)
    with pytest.raises(ValueError, match="recentre_below 3 must be at most 1.5"):
        training.SB3Config(recentre_below=3.0)
    with pytest.raises(ValueError, match="set heave_timed too"):
        training.SB3Config(retimed_weight=4.0)


def test_the_cloned_policy_flies_towards_the_pad(tmp_path):
    """Cloning from the expert's demonstrations moves the policy's set-points towards the
    expert's: its mean squared error on fresh demonstrations falls well below the untrained
    policy's."""
    config = training.SB3Config(
        **{**TINY, "demonstrations": 1500, "clone_updates": 300, "clone_batch": 64}
    )
    data, _ = training.demonstrations(config, progress=False)
    held_out, _ = training.demonstrations(training.SB3Config(**{**TINY, "seed": 5}), False)
    envs = training.LandingVecEnv(2, 0, **config.world())
    model = training._new_model(config, envs)

    def error() -> float:
        obs = {k: held_out[k] for k in (training.FRAMES, training.SENSORS)}
        predicted, _ = model.predict(obs, deterministic=True)
        return float(np.mean((predicted - held_out["actions"]) ** 2))

    before = error()
    log = training.ScalarLog(tmp_path)
    training.clone(model, data, config, log, progress=False)
    log.close()
    assert error() < 0.5 * before


@pytest.mark.parametrize("profile", [False, True])
def test_the_agent_reads_the_sensors_it_was_trained_with(tmp_path, profile):
    """A train-sb3 model plays through evaluation's sensor view: its observation is the
    frames and the features of the readings it was handed, never the ground truth, the
    deck profile among them when it was trained with it."""
    envs = training.LandingVecEnv(1, 0, profile, **training.SB3Config().world())
    model = training._new_model(training.SB3Config(**TINY), envs)
    agent = SB3Agent(model)
    env = gym.make(CONTINUOUS, **training.SB3Config().world())
    obs, info = env.reset(seed=3)
    with pytest.raises(ValueError, match="observe"):
        agent.act(obs)
    agent.observe(deckland.envs.base.SensorReadings(info))
    assert np.array_equal(agent.sensors, readings_features(info, profile))
    assert agent.sensors.shape == (SENSOR_FEATURES + profile * PROFILE_FEATURES,)
    # Training sees what the agent builds from the same drone's readings.
    trained_on = envs.reset()[training.SENSORS][0]
    readings = {key: value[0] for key, value in envs.core.infos(envs.all).items()}
    assert np.array_equal(trained_on, readings_features(readings, profile))
    action = agent.act(obs)
    assert action.shape == (4,) and np.all(np.abs(action) <= 1)


@pytest.mark.parametrize("profile", [False, True])
def test_a_shipped_policy_flies_as_its_run_did(tmp_path, monkeypatch, profile):
    """register-model ships a train-sb3 run's model.zip as an fp16 policy file with its
    checksum: it loads by name as an agent of the continuous landing, and its set-points
    are the zip's to fp16's precision; a damaged file or a policy passed as a DQN network
    is refused in one line."""
    from safetensors import safe_open
    from safetensors.torch import load_file, save_file

    from deckland.agents import zoo
    from deckland.agents.factory import agent_tasks
    from deckland.agents.serialization import META_KEY, load_model_file, load_network
    from deckland.training.ship import register

    models = tmp_path / "models"
    models.mkdir()
    monkeypatch.setattr(zoo, "MODEL_DIR", models)
    monkeypatch.setattr(zoo, "REGISTRY", models / "MODELS.json")
    envs = training.LandingVecEnv(1, 0, profile, **training.SB3Config().world())
    model = training._new_model(training.SB3Config(**TINY), envs)
    with torch.no_grad():  # a policy that is not at its initial weights
        for p in model.policy.parameters():
            p.add_(0.05 * torch.randn_like(p))
    run = tmp_path / "run"
    run.mkdir()
    model.save(run / training.MODEL)
    (run / training.SUMMARY).write_text('{"steps": 4096, "seconds": 10.0}')
    target = register("ppo-test", run, {"recipe": "tiny"})
    shipped = zoo.registry()["ppo-test"]
    assert shipped["task"] == "continuous"
    assert shipped["wall_clock_s"] == 10.0 and "seconds" not in shipped
    assert agent_tasks("ppo-test") == ("continuous",)
    agent = zoo.load_model("ppo-test")
    assert agent.env_id == CONTINUOUS
    env = gym.make(CONTINUOUS, **training.SB3Config().world())
    obs, info = env.reset(seed=3)
    zipped = SB3Agent(str(run / training.MODEL))
    for player in (agent, zipped):
        player.observe(deckland.envs.base.SensorReadings(info))
    np.testing.assert_allclose(agent.act(obs), zipped.act(obs), atol=0.02)
    with pytest.raises(ValueError, match="PPO policy, not a DQN network"):
        load_network(target)
    # A sensor count that is neither layout's is refused, not played on the wrong features.
    with safe_open(target, "pt") as opened:
        meta = json.loads(opened.metadata()[META_KEY])
    assert meta["sensors"] == SENSOR_FEATURES + profile * PROFILE_FEATURES
    odd = tmp_path / "odd.safetensors"
    save_file(load_file(target), odd, metadata={META_KEY: json.dumps({**meta, "sensors": 40})})
    with pytest.raises(ValueError, match="mangles.*sensors"):
        load_model_file(odd)
    data = bytearray(target.read_bytes())
    data[len(data) // 2] ^= 0xFF
    target.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="fails its checksum") as error:
        zoo.load_model("ppo-test")
    assert "\n" not in str(error.value)


def test_the_refitted_std_is_the_likelihoods_maximum(tmp_path):
    """refit_std sets the policy's deviation to its residuals on the demonstrations: the
    demonstrations' log-likelihood is then higher than at half or twice that deviation."""
    config = training.SB3Config(**{**TINY, "demonstrations": 200, "refit_std": True})
    data, _ = training.demonstrations(config, progress=False)
    envs = training.LandingVecEnv(2, 0, **config.world())
    model = training._new_model(config, envs)
    log = training.ScalarLog(tmp_path)
    training.clone(model, data, config, log, progress=False)
    log.close()
    policy = model.policy
    fitted = policy.log_std.detach().clone()
    np.testing.assert_allclose(
        np.exp(fitted.numpy()), training.residual_std(policy, data), rtol=1e-5
    )
    obs = policy.obs_to_tensor({k: data[k] for k in (training.FRAMES, training.SENSORS)})[0]
    actions = torch.as_tensor(data["actions"])

    def likelihood(log_std) -> float:
        with torch.no_grad():
            policy.log_std.copy_(log_std)
            return float(policy.evaluate_actions(obs, actions)[1].mean())

    best = likelihood(fitted)
    assert best > likelihood(fitted + np.log(2.0)) and best > likelihood(fitted - np.log(2.0))


@pytest.mark.parametrize("recipe", ["recipe", "dagger", "first"])
def test_each_ppo_recipe_is_a_valid_config_that_trains_on_the_training_waters(recipe):
    """The shipped recipe and the two it replaced stay loadable (their figures in the docs
    are measured again from them), and none trains on a validation or test texture."""
    path = Path(__file__).resolve().parents[2] / "configs" / "sb3-ppo-sea" / f"{recipe}.toml"
    config = training.config_from_file(str(path))
    assert config.textures == "water-train"
    assert config.steps > 0 and config.demonstrations > 0
