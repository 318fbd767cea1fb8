"""``deckland train-sb3``: Stable-Baselines3's PPO on the continuous landing at sea.

The continuous-control baseline that the thesis left as future work (§6.3.1): one policy
that flies the whole landing with velocity set-points on
``deckland/LandingContinuous-v0``, in the sea suites' world, seeing what a real drone
sees: the bottom camera's frames and its range finder and barometer
(:func:`deckland.agents.sb3.sensor_features`).

From nothing, PPO meets the pad too rarely in 20 m of descent to learn from it, so the
run starts the way the DQNs do, from the privileged expert's demonstrations: the policy is
cloned from them (the expert's set-points' log-likelihood, the value regressed on the
demonstrations' returns), then PPO trains it on its own flights. The evaluation on the
training waters' own seeds picks the model (``model.zip``); the benchmark's validation
and test splits are never seen.

A run writes into its folder as it goes: ``config.json``, ``scalars.csv``, ``model.zip``
(the best evaluation), ``last.zip`` and ``checkpoint/``. A killed run resumes exactly from
its last checkpoint, taken between PPO's rollouts.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import pickle
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from deckland import checks, files
from deckland.agents.expert import (
    DESCENT_ZONE_PER_METRE,
    LANDING_LAND_WITHIN,
    LANDING_TOUCHDOWN_HEIGHT,
    deck_ahead,
    expert_setpoints,
)
from deckland.agents.sb3 import FRAMES, SENSORS, SB3Agent, sensor_features
from deckland.agents.sb3 import sensor_observation_space as _sensor_space
from deckland.envs.base import SETTLE_SECONDS
from deckland.envs.continuous import DEFAULT_CONTROL
from deckland.envs.detection import MOVE_SECONDS
from deckland.sim.markers import PAD_SIZE
from deckland.sim.waves import SEA_STATES
from deckland.training.config import VALIDATION_SEED, ConfigError, check_field_types, read_toml
from deckland.training.log import ScalarLog, progress_bar
from deckland.training.loop import _stop_requests

CONFIG = "config.json"
MODEL = "model.zip"
"""The best evaluation's policy: what ``sb3:RUN/model.zip`` plays."""
LAST = "last.zip"
CHECKPOINT = "checkpoint"
SUMMARY = "summary.json"
"""Written when the run ends: its steps, seconds and best evaluation."""
RETIMED = "retimed"
"""The demonstrations' key of whether the heave timing changed a transition's label."""
RUN_FILES = (CONFIG, MODEL, LAST, CHECKPOINT, SUMMARY, "scalars.csv", "tensorboard")


@dataclass(frozen=True)
class SB3Config:
    """Every setting of a ``train-sb3`` run (saved as ``config.json`` beside it)."""

    steps: int = 200_000
    """PPO's environment steps in all (demonstrations not counted)."""
    num_envs: int = 8
    textures: str = "water-train"
    sea_state: int = 3
    """The training deck's sea state (``usv-sea-state-N``), the middle of the suites' 0–5."""
    wind: float = 6.0
    """Mean wind in m/s, with turbulence and gusts, as the marine DQNs train in."""
    camera_tier: str = "real"
    gimbal: bool = True
    aerodynamics: bool = True
    range_hz: float = 10.0
    """The rest of the sea tests' world: a real camera's frames from a gimballed camera,
    drag and ground effect, the range finder's readings at 10 Hz."""
    demonstrations: int = 20_000
    """Expert transitions that the policy is cloned from before PPO; 0: PPO from nothing."""
    demonstration_noise: float = 0.3
    """Standard deviation of the noise added to the expert's flown set-points (its labels
    stay clean), so that the clone also sees how to come back from a drift."""
    climb_outside: float = 0.0
    """The expert's labels climb while the pad is farther off than this share of the
    height (``expert_setpoints``' ``climb_outside``); 0: they never climb."""
    climb_ceiling: float = 0.0
    """Those climbs only below this height (m); 0: at any height."""
    descent_cone: float = DESCENT_ZONE_PER_METRE
    """The expert's labels descend while the pad is within this many metres per metre of
    height (``expert_setpoints``' ``descent_cone``; the discrete expert's by default)."""
    land_within: float = LANDING_LAND_WITHIN
    """Below 1.5 m, the labels descend only within this distance (m) of the pad's centre on
    either body axis (``expert_setpoints``' ``land_within``; below the pad's half-side)."""
    recentre_below: float = 0.0
    """Below this height (m) the labels of a drone outside the landing zone climb rather
    than hold (``expert_setpoints``' ``recentre_below``); 0: they hold."""
    heave_timed: bool = False
    """The labels look ahead at the deck's own future (``deck_ahead``) and time their
    descent to its heave (``time_to_heave``): a descent the deck would meet hard hovers,
    and a hover it would meet climbs."""
    deck_profile: bool = False
    """The policy also sees the deck's height over the last 8 s (``deck_profile``), so
    that it can tell the heave's phase and learn the timed labels' waits."""
    retimed_weight: float = 1.0
    """Cloning draws the transitions whose label the timing changed this many times as
    often as the others, so that the few waits near the deck are not averaged away."""
    dagger_rounds: int = 0
    """Rounds of DAgger (Ross et al. 2011) after the first clone: the clone flies, the
    expert labels every state it reaches, and the clone trains again on all the labels so
    far. It learns to recover from its own mistakes as well as from the noise added to
    the expert's flights."""
    dagger_steps: int = 10_000
    """Transitions each DAgger round collects."""
    clone_updates: int = 2_000
    """Cloning's updates at the start and again after each DAgger round."""
    clone_batch: int = 128
    clone_lr: float = 3e-4
    refit_std: bool = False
    """After each cloning, set the policy's standard deviation to its residuals' on the
    demonstrations (the likelihood's maximum), which the clone's few thousand Adam steps
    leave far from, since Adam moves the log-deviation by about the learning rate a step."""
    lr: float = 1e-4
    n_steps: int = 128
    """Steps per env in each PPO rollout."""
    batch_size: int = 256
    n_epochs: int = 4
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.1
    """Small, so that PPO's first updates, with a value still rough, keep the clone."""
    ent_coef: float = 0.0
    eval_every: int = 16_384
    eval_episodes: int = 6
    """Episodes per evaluation test."""
    eval_sea_states: tuple[int, ...] = (0, 1, 2, 3, 4, 5)
    eval_winds: tuple[float, ...] = (0.0, 6.0)
    """The evaluation's tests: each sea state in each wind, as the sea suites fly them."""
    checkpoint_every: int = 16_384
    torch_threads: int = 2
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("eval_sea_states", "eval_winds"):  # TOML and config.json give lists
            if isinstance(getattr(self, name), list):
                object.__setattr__(self, name, tuple(getattr(self, name)))
        check_field_types(self)
        from deckland.sim.texture_sets import texture_names

        texture_names(self.textures)  # an unknown set fails at the start
        for name in ("steps", "num_envs", "clone_batch", "n_steps", "batch_size", "n_epochs"):
            checks.positive_int(name, getattr(self, name))
        for name in ("eval_every", "eval_episodes", "checkpoint_every", "torch_threads"):
            checks.positive_int(name, getattr(self, name))
        for name in ("demonstrations", "clone_updates", "dagger_rounds"):
            checks.integer(name, getattr(self, name), minimum=0)
        checks.positive_int("dagger_steps", self.dagger_steps)
        checks.positive_number("retimed_weight", self.retimed_weight)
        if self.retimed_weight != 1.0 and not self.heave_timed:
            raise ConfigError(
                "retimed_weight",
                "retimed_weight weights the heave timing's labels: set heave_timed too",
            )
        if self.dagger_rounds and not self.demonstrations:
            raise ConfigError(
                "dagger_rounds", "DAgger's rounds follow the first clone: set demonstrations too"
            )
        for name in ("lr", "clone_lr", "clip_range", "gamma", "gae_lambda"):
            checks.positive_number(name, getattr(self, name))
        non_negative = ("wind", "demonstration_noise", "ent_coef", "climb_outside")
        for name in (*non_negative, "climb_ceiling", "recentre_below"):
            checks.number(name, getattr(self, name), minimum=0.0)
        if self.recentre_below > LANDING_TOUCHDOWN_HEIGHT:
            raise ConfigError(
                "recentre_below",
                f"recentre_below {self.recentre_below:g} must be at most"
                f" {LANDING_TOUCHDOWN_HEIGHT:g} m, where the landing zone starts; higher up"
                " the descent cone and climb_outside govern",
            )
        checks.positive_number("descent_cone", self.descent_cone)
        checks.positive_number("land_within", self.land_within)
        if self.land_within >= PAD_SIZE / 2:
            raise ConfigError(
                "land_within",
                f"land_within {self.land_within:g} must be below the pad's half-side"
                f" {PAD_SIZE / 2:.2f} m, or the labels land beside it",
            )
        if self.climb_outside and self.descent_cone >= self.climb_outside:
            raise ConfigError(
                "descent_cone",
                f"descent_cone {self.descent_cone:g} must be below climb_outside"
                f" {self.climb_outside:g}, or the expert never climbs",
            )
        for state in (self.sea_state, *self.eval_sea_states):
            if state not in SEA_STATES:
                valid = ", ".join(map(str, SEA_STATES))
                raise ConfigError("sea_state", f"sea state {state!r} must be one of {valid}")
        if not self.eval_sea_states or not self.eval_winds:
            raise ConfigError("eval_winds", "eval_sea_states and eval_winds need an entry each")
        for wind in self.eval_winds:
            checks.number("eval_winds", wind, minimum=0.0)

    @property
    def expert_settings(self) -> dict:
        """The settings of the expert's labels (the keywords of the env's ``expert``)."""
        keys = (
            "climb_outside", "climb_ceiling", "descent_cone", "land_within", "recentre_below",
            "heave_timed",
        )  # fmt: skip
        return {key: getattr(self, key) for key in keys}

    @property
    def pretrain_updates(self) -> int:
        """Cloning's updates in all: the first clone's and each DAgger round's."""
        return self.clone_updates * (1 + self.dagger_rounds) if self.demonstrations else 0

    def world(self, sea_state: int | None = None, wind: float | None = None) -> dict:
        """The env arguments of the run's world, at its own (or the given) sea state and
        wind."""
        state = self.sea_state if sea_state is None else sea_state
        return {
            "textures": self.textures,
            "platform": f"usv-sea-state-{state}",
            "wind": self.wind if wind is None else wind,
            "aerodynamics": self.aerodynamics,
            "camera_tier": self.camera_tier,
            "range_hz": self.range_hz,
            "gimbal": self.gimbal,
        }


def config_from_file(path: str | None, **overrides) -> SB3Config:
    """A config from a TOML file (or the defaults), then the options that were given."""
    values = read_toml(path) if path else {}
    values.update({k: v for k, v in overrides.items() if v is not None})
    names = {f.name for f in dataclasses.fields(SB3Config)}
    unknown = set(values) - names
    if unknown:
        valid = ", ".join(sorted(names))
        raise ValueError(f"unknown config keys {sorted(unknown)}; valid: {valid}")
    try:
        return SB3Config(**values)
    except ValueError as error:
        raise ValueError(f"{path}: {error}" if path else str(error)) from None


def expert_labels(
    core, index: np.ndarray, heave_timed: bool = False, look_ahead: float | None = None, **settings
) -> np.ndarray:
    """The privileged expert's set-points for the drones ``index`` of a continuous landing's
    ``core`` (training and diagnosis only), with ``expert_setpoints``' keyword settings;
    ``heave_timed``: timed to the deck's own future (``look_ahead`` seconds of it, by
    default the two steps')."""
    if look_ahead is not None and not heave_timed:
        raise ValueError("look_ahead limits the heave timing's future: set heave_timed too")
    if {key: getattr(core, key) for key in DEFAULT_CONTROL} != DEFAULT_CONTROL:
        raise ValueError(
            f"the expert labels set-points held {MOVE_SECONDS:g} s and settled"
            f" {SETTLE_SECONDS:g} s, but this env's are {core.hold_seconds:g} s and"
            f" {core.settle_seconds:g} s: train with hold_seconds={MOVE_SECONDS:g},"
            f" settle_seconds={SETTLE_SECONDS:g}"
        )
    infos = core.infos(index)
    ahead = None
    if heave_timed:
        ahead = deck_ahead(core.world, index, core.settle_seconds, look_ahead)
    return expert_setpoints(infos["offset"], infos["uav_yaw"], ahead=ahead, **settings)


class LandingVecEnv:
    """``deckland/LandingContinuous-v0`` batched, as Stable-Baselines3's ``VecEnv``: the
    observation a ``Dict`` of frames and sensor features, each finished episode reset in
    the same step (its last observation in ``info["terminal_observation"]``)."""

    def __new__(cls, *args, **kwargs):
        # Built on SB3's base class only here, so importing this module needs no SB3.
        from stable_baselines3.common.vec_env import VecEnv

        class _Landing(_LandingVecEnv, VecEnv):
            pass

        return _Landing(*args, **kwargs)


class _LandingVecEnv:
    def __init__(self, num_envs: int, seed: int, profile: bool = False, **world) -> None:
        from deckland.envs.continuous import LandingContinuousVectorEnv

        self.batch = LandingContinuousVectorEnv(num_envs, **world)
        self.core = self.batch.core
        self.all = np.arange(num_envs)
        self.seed_value = seed
        frames = self.batch.single_observation_space
        self.profile = profile
        space = _sensor_space(frames, profile)
        super().__init__(num_envs, space, self.batch.single_action_space)
        self.actions = None
        self.returns = np.zeros(num_envs)

    # --- what SB3 calls
    def reset(self):
        self.batch.reset(seed=self.seed_value)
        self.returns[:] = 0.0
        return self._observation(self.all)

    def step_async(self, actions) -> None:
        self.actions = np.clip(np.asarray(actions, np.float32), -1.0, 1.0)

    def step_wait(self):
        rewards, terminated, truncated = self.core.step(self.all, self.actions)
        self.returns += rewards
        done = terminated | truncated
        obs = self._observation(self.all)
        infos = [{} for _ in self.all]
        restart = np.flatnonzero(done)
        for i in restart:
            infos[i] = {
                "terminal_observation": {key: value[i].copy() for key, value in obs.items()},
                "TimeLimit.truncated": bool(truncated[i] and not terminated[i]),
                "is_success": bool(self.core.success[i]),
                "episode": {"r": float(self.returns[i]), "l": int(self.core.steps[i])},
            }
        if len(restart):
            self.core.reset(restart, self.batch.np_random)
            self.returns[restart] = 0.0
            for key, value in self._observation(restart).items():
                obs[key][restart] = value
        return obs, rewards.astype(np.float32), done, infos

    def close(self) -> None:
        pass

    def get_attr(self, attr_name, indices=None):
        return [getattr(self, attr_name, None) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name, value, indices=None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name, *args, indices=None, **kwargs):
        raise AttributeError(f"the landing batch has no per-env method {method_name!r}")

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False for _ in self._get_indices(indices)]

    # --- deckland's own
    def _observation(self, index: np.ndarray) -> dict:
        infos = self.core.infos(index)
        features = sensor_features(
            infos["range"], infos["baro_altitude"], infos["range_history"], self.profile
        )
        return {FRAMES: self.core.obs[index].copy(), SENSORS: features}

    def expert(self, **settings) -> np.ndarray:
        """The privileged expert's set-points for every drone (training only)."""
        return expert_labels(self.core, self.all, **settings)

    def get_state(self) -> dict:
        return {"batch": self.batch.get_state(), "returns": self.returns.copy()}

    def set_state(self, state: dict) -> None:
        self.batch.set_state(state["batch"])
        self.returns[...] = state["returns"]


def demonstrations(
    config: SB3Config, progress: bool, policy=None, dagger_round: int = 0
) -> tuple[dict[str, np.ndarray], float]:
    """Expert-labelled transitions: observations, the expert's clean set-points, and the
    discounted return from each (episodes cut off by the end of the collection are
    dropped, having no return yet); and the share of the flights that landed. Without
    ``policy``: ``config.demonstrations`` of the expert's own flights; with it (a DAgger
    round): ``config.dagger_steps`` of the policy's. Either flight adds
    ``demonstration_noise`` to its set-points."""
    seed = config.seed + 1 + 1000 * dagger_round
    envs = LandingVecEnv(config.num_envs, seed, config.deck_profile, **config.world())
    rng = np.random.default_rng(seed)
    obs = envs.reset()
    wanted = config.demonstrations if policy is None else config.dagger_steps
    kept: dict[str, list] = {FRAMES: [], SENSORS: [], "actions": [], "returns": [], RETIMED: []}
    pending = [[] for _ in range(config.num_envs)]
    desc = "demonstrations" if policy is None else f"dagger round {dagger_round}"
    bar = progress_bar(wanted, 0, desc, "step", progress)
    collected, landed, episodes = 0, 0, 0
    while collected < wanted:
        label = envs.expert(**config.expert_settings)
        retimed = np.zeros(config.num_envs, bool)
        if config.heave_timed:
            untimed = envs.expert(**{**config.expert_settings, "heave_timed": False})
            retimed = label[:, 2] != untimed[:, 2]
        chosen = label if policy is None else policy.predict(obs, deterministic=True)[0]
        flown = np.clip(chosen + rng.normal(0.0, config.demonstration_noise, label.shape), -1, 1)
        envs.step_async(flown)
        next_obs, rewards, done, infos = envs.step_wait()
        for i in range(config.num_envs):
            pending[i].append(
                (obs[FRAMES][i], obs[SENSORS][i], label[i], float(rewards[i]), retimed[i])
            )
            if done[i]:
                value = 0.0
                for frames, sensors, action, reward, changed in reversed(pending[i]):
                    value = reward + config.gamma * value
                    kept[FRAMES].append(frames)
                    kept[SENSORS].append(sensors)
                    kept["actions"].append(action)
                    kept["returns"].append(value)
                    kept[RETIMED].append(changed)
                collected += len(pending[i])
                landed += infos[i]["is_success"]
                episodes += 1
                bar.update(len(pending[i]))
                pending[i] = []
        obs = next_obs
    bar.close()
    return {key: np.asarray(value) for key, value in kept.items()}, landed / max(episodes, 1)


def pretrain(model, config: SB3Config, log: ScalarLog, progress: bool) -> None:
    """The clone of the expert's demonstrations, then each DAgger round's: the policy
        flies, the expert's labels of its flights join the data, and the policy clones all of
        it again. It logs how often the noisy flights of each collection landed (the
    expert's at update 0, each round's at the update its cloning starts from)."""
    data, landed = demonstrations(config, progress)
    log.add("pretrain/flights_landed", landed, 0)
    clone(model, data, config, log, progress)
    for dagger_round in range(1, config.dagger_rounds + 1):
        flown, landed = demonstrations(config, progress, model, dagger_round)
        log.add("pretrain/flights_landed", landed, dagger_round * config.clone_updates)
        data = {key: np.concatenate([data[key], flown[key]]) for key in flown}
        clone(model, data, config, log, progress, first_update=dagger_round * config.clone_updates)


def clone(
    model,
    data: dict[str, np.ndarray],
    config: SB3Config,
    log: ScalarLog,
    progress: bool,
    first_update: int = 0,
):
    """Behaviour cloning of PPO's policy on ``data``: the expert's set-points'
    log-likelihood, and the value regressed on the returns (logged from update
    ``first_update`` on)."""
    import torch

    policy = model.policy
    optimizer = torch.optim.Adam(policy.parameters(), lr=config.clone_lr)
    rng = np.random.default_rng(config.seed + 2 + first_update)
    bar = progress_bar(config.clone_updates, 0, "cloning", "update", progress)
    n = len(data["actions"])
    odds = None
    if config.retimed_weight != 1.0:
        weights = np.where(data[RETIMED], config.retimed_weight, 1.0)
        odds = weights / weights.sum()
    for update in range(config.clone_updates):
        if odds is None:
            pick = rng.integers(0, n, config.clone_batch)
        else:
            pick = rng.choice(n, config.clone_batch, p=odds)
        obs = policy.obs_to_tensor({key: data[key][pick] for key in (FRAMES, SENSORS)})[0]
        actions = torch.as_tensor(data["actions"][pick])
        returns = torch.as_tensor(data["returns"][pick], dtype=torch.float32)
        values, log_prob, _ = policy.evaluate_actions(obs, actions)
        value_loss = torch.nn.functional.mse_loss(values.flatten(), returns)
        loss = -log_prob.mean() + 0.5 * value_loss
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        if update % 50 == 0 or update == config.clone_updates - 1:
            step = first_update + update
            log.add("pretrain/log_likelihood", float(log_prob.mean().detach()), step)
            log.add("pretrain/value_loss", float(value_loss.detach()), step)
        bar.update(1)
    bar.close()
    if config.refit_std:
        fitted = residual_std(policy, data)
        with torch.no_grad():
            policy.log_std.copy_(torch.as_tensor(np.log(fitted), dtype=torch.float32))
        last = first_update + config.clone_updates
        for axis, value in enumerate(fitted):
            log.add(f"pretrain/fitted_std_{axis}", float(value), last)


def residual_std(policy, data: dict[str, np.ndarray], chunk: int = 512) -> np.ndarray:
    """Per action axis, the root-mean-square difference between the policy's mean
    set-point and the demonstrations' labels."""
    import torch

    squared = np.zeros(data["actions"].shape[1])
    with torch.no_grad():
        for start in range(0, len(data["actions"]), chunk):
            window = slice(start, start + chunk)
            obs = policy.obs_to_tensor({key: data[key][window] for key in (FRAMES, SENSORS)})[0]
            mean = policy.get_distribution(obs).distribution.mean.numpy()
            squared += ((mean - data["actions"][window]) ** 2).sum(axis=0)
    return np.sqrt(squared / len(data["actions"]))


def evaluation_tests(config: SB3Config) -> list[tuple[str, dict]]:
    """The periodic evaluation's tests: each of its sea states in each of its winds, in
    the training waters (seeds from ``VALIDATION_SEED``, which training never draws)."""
    return [
        (f"sea state {state}, wind {wind:g}", config.world(sea_state=state, wind=wind))
        for wind in config.eval_winds
        for state in config.eval_sea_states
    ]


def evaluate_policy(model, config: SB3Config) -> float:
    """The policy's landing rate on :func:`evaluation_tests`, as the benchmark plays it."""
    from deckland.envs.tasks import TASKS
    from deckland.evaluation import evaluate

    agent = SB3Agent(model)
    env_id = TASKS["continuous"].env_id
    rates = [
        evaluate(agent, env_id, config.eval_episodes, VALIDATION_SEED, False, **kwargs)[
            "success_rate"
        ]
        for _, kwargs in evaluation_tests(config)
    ]
    return float(np.mean(rates))


def _new_model(config: SB3Config, envs):
    from stable_baselines3 import PPO

    return PPO(
        "MultiInputPolicy",
        envs,
        learning_rate=config.lr,
        n_steps=config.n_steps,
        batch_size=config.batch_size,
        n_epochs=config.n_epochs,
        gamma=config.gamma,
        gae_lambda=config.gae_lambda,
        clip_range=config.clip_range,
        ent_coef=config.ent_coef,
        policy_kwargs={"net_arch": {"pi": [256], "vf": [256]}},
        seed=config.seed,
        device="cpu",
        verbose=0,
    )


def _save_checkpoint(model, envs, out: Path, extra: dict) -> None:
    """The run's state between rollouts, written whole or not at all."""
    import torch

    buffer = io.BytesIO()
    model.save(buffer)
    state = {
        "model": buffer.getvalue(),
        "envs": envs.get_state(),
        "last_obs": model._last_obs,
        "last_episode_starts": model._last_episode_starts,
        "num_timesteps": model.num_timesteps,
        "n_updates": model._n_updates,
        "torch_rng": torch.get_rng_state(),
        # SB3 draws PPO's minibatches from numpy's legacy global generator.
        "numpy_rng": np.random.get_state(),  # noqa: NPY002
        **extra,
    }
    folder = out / CHECKPOINT
    folder.mkdir(exist_ok=True)
    files.write_bytes(folder / "state.pkl", pickle.dumps(state))


SETTINGS_ADDED = {
    "dagger_rounds": 0,
    "dagger_steps": 10_000,
    "climb_outside": 0.0,
    "climb_ceiling": 0.0,
    "descent_cone": 0.08,
    "land_within": 0.5,
    "recentre_below": 0.0,
    "heave_timed": False,
    "retimed_weight": 1.0,
    "deck_profile": False,
}
"""Settings added after runs were made, with the value those runs had: a run whose
``config.json`` lacks one ran with this, whatever the default is now."""


def _check_same_settings(out: Path, config: SB3Config) -> None:
    """Refuse to resume a run under settings other than its own."""
    saved = {**SETTINGS_ADDED, **json.loads((out / CONFIG).read_text())}
    current = json.loads(json.dumps(dataclasses.asdict(config)))  # tuples as JSON lists
    if saved != current:
        changed = sorted(k for k in {*saved, *current} if saved.get(k) != current.get(k))
        raise ValueError(
            f"{out} was trained with other settings ({', '.join(changed)}): resume it with"
            " its own config.json, or start over with --force"
        )


def _load_checkpoint(out: Path, config: SB3Config, envs):
    import torch
    from stable_baselines3 import PPO

    path = out / CHECKPOINT / "state.pkl"
    try:
        state = pickle.loads(path.read_bytes())
        model = PPO.load(io.BytesIO(state["model"]), env=envs, device="cpu")
    except Exception as error:  # noqa: BLE001 - any damage reads as one clear message
        raise ValueError(
            f"checkpoint {path} is unreadable ({type(error).__name__}): start over with --force"
        ) from None
    envs.set_state(state["envs"])
    model._last_obs = state["last_obs"]
    model._last_episode_starts = state["last_episode_starts"]
    model.num_timesteps = state["num_timesteps"]
    model._n_updates = state["n_updates"]
    torch.set_rng_state(state["torch_rng"])
    np.random.set_state(state["numpy_rng"])  # noqa: NPY002
    return model, state


def train_sb3(
    config: SB3Config, out: str | Path, resume: bool = False, force: bool = False, progress=True
) -> dict:
    """Run (or continue) a ``train-sb3`` run into ``out``; its summary (steps, seconds,
    best evaluation and its step). A folder that holds a run is refused unless ``resume``
    or ``force``; SIGINT/SIGTERM save a checkpoint at the next rollout and raise
    ``deckland.files.Interrupted``."""
    import torch
    from stable_baselines3.common.callbacks import BaseCallback

    out = checks.output_folder("--out", out)
    existing = [out / name for name in RUN_FILES if (out / name).exists()]
    if resume and (out / CONFIG).is_file():
        _check_same_settings(out, config)
    if resume and (out / SUMMARY).is_file():
        return json.loads((out / SUMMARY).read_text())  # finished: nothing left to run
    if resume and not (out / CHECKPOINT / "state.pkl").is_file():
        resume, force = False, True  # stopped before its first checkpoint: nothing to lose
    if existing and not (resume or force):
        raise ValueError(
            f"{out} holds a run; use --resume to continue it, or --force to start over"
        )
    torch.set_num_threads(config.torch_threads)
    envs = LandingVecEnv(config.num_envs, config.seed, config.deck_profile, **config.world())
    if resume:
        model, state = _load_checkpoint(out, config, envs)
        log = ScalarLog(out, (model.num_timesteps, config.pretrain_updates))
    else:
        for path in existing:
            shutil.rmtree(path) if path.is_dir() else path.unlink()
        out.mkdir(parents=True, exist_ok=True)
        files.write_text(out / CONFIG, json.dumps(dataclasses.asdict(config), indent=2))
        log = ScalarLog(out)
        started = time.perf_counter()
        model = _new_model(config, envs)
        if config.demonstrations:
            pretrain(model, config, log, progress)
        cloned_seconds = time.perf_counter() - started
        model._last_obs = envs.reset()
        model._last_episode_starts = np.ones(config.num_envs, bool)
        score = evaluate_policy(model, config)
        log.add("eval/success", score, 0)
        model.save(out / MODEL)
        state = {"best": score, "best_step": 0, "seconds": time.perf_counter() - started}
        state["cloning_seconds"] = cloned_seconds
        state.update(next_eval=config.eval_every, next_checkpoint=config.checkpoint_every)
        _save_checkpoint(model, envs, out, state)
    keep = ("best", "best_step", "seconds", "cloning_seconds", "next_eval", "next_checkpoint")
    run = {key: state[key] for key in keep}
    bar = progress_bar(config.steps, model.num_timesteps, "train-sb3 ppo", "step", progress)
    clock = {"since": time.perf_counter(), "seconds": run["seconds"]}

    def seconds() -> float:
        return clock["seconds"] + time.perf_counter() - clock["since"]

    class Run(BaseCallback):
        def __init__(self, requested: list) -> None:
            super().__init__()
            self.requested = requested
            self.stop = False

        def _on_rollout_start(self) -> None:
            steps = self.model.num_timesteps
            # PPO's last update's figures (approximate KL, clip fraction, losses, std).
            for name, value in self.model.logger.name_to_value.items():
                if name.startswith("train/") and name != "train/n_updates":
                    log.add("ppo/" + name.removeprefix("train/"), float(value), steps)
            if steps >= run["next_eval"]:
                score = evaluate_policy(self.model, config)
                log.add("eval/success", score, steps)
                if score > run["best"]:
                    run.update(best=score, best_step=steps)
                    self.model.save(out / MODEL)
                run["next_eval"] += config.eval_every
            if steps >= run["next_checkpoint"] or self.requested:
                run["seconds"] = seconds()
                _save_checkpoint(self.model, envs, out, run)
                run["next_checkpoint"] = steps + config.checkpoint_every
                self.stop = bool(self.requested)

        def _on_step(self) -> bool:
            bar.update(config.num_envs)
            for info in self.locals["infos"]:
                if "episode" in info:
                    log.add("train/success", float(info["is_success"]), self.model.num_timesteps)
            return not self.stop

    with _stop_requests() as requested, contextlib.ExitStack() as closing:
        closing.callback(log.close)
        closing.callback(bar.close)
        remaining = config.steps - model.num_timesteps
        if remaining > 0:
            model.learn(remaining, callback=Run(requested), reset_num_timesteps=False)
        if requested:
            raise files.Interrupted(
                f"stopped by {requested[0]} at step {model.num_timesteps}; the checkpoint is"
                f" saved: rerun with --resume to continue"
            )
        score = evaluate_policy(model, config)
        log.add("eval/success", score, model.num_timesteps)
        if score > run["best"]:
            run.update(best=score, best_step=model.num_timesteps)
            model.save(out / MODEL)
        model.save(out / LAST)
        run["seconds"] = seconds()
    summary = {"steps": model.num_timesteps, **{k: run[k] for k in keep[:4]}}
    files.write_text(out / SUMMARY, json.dumps(summary, indent=2))
    return summary
