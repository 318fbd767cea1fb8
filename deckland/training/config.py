"""A training run's settings: ``TrainConfig``, the presets, and configs from TOML files.

Every setting of a run is a field here, so that a run is repeated from its
``config.json`` or from a stage file under ``configs/<model>/``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib

from deckland.agents.base import HIDDEN, INPUT_NORMS
from deckland.envs.tasks import TASKS, get_task
from deckland.sim.camera_tier import camera_tier
from deckland.sim.grounds import is_validation_ground
from deckland.sim.texture_sets import texture_names
from deckland.sim.wind import WindConfig


class ConfigError(ValueError):
    """A bad setting; ``field`` names it, so a message can name the file it came from."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(message)
        self.field = field


_HELD_OUT_WATERS = frozenset(texture_names("water-validation"))


def _held_out(name: str) -> bool:
    """Whether a texture is kept for validation: a wide validation ground or a held-out
    water of ``water-validation``."""
    return is_validation_ground(name) or name in _HELD_OUT_WATERS


VALIDATION_SEED = 10_000
"""First seed of the periodic evaluation's episodes; training's own episodes never reach it."""


def check_field_types(config) -> None:
    """Each field of dataclass ``config`` of the type its default has (a TOML typo fails
    here, in one line)."""
    for f in dataclasses.fields(config):
        value, default = getattr(config, f.name), f.default
        if default is None or default is dataclasses.MISSING:
            continue
        if isinstance(default, bool):
            ok = isinstance(value, bool)
        elif isinstance(default, int):
            ok = type(value) is int
        elif isinstance(default, float):
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        elif isinstance(default, tuple):
            ok = isinstance(value, tuple)
        elif f.name == "textures":
            ok = isinstance(value, (str, tuple))
        else:
            ok = isinstance(value, type(default))
        if not ok:
            kind = (
                "true or false"
                if isinstance(default, bool)
                else "a whole number"
                if isinstance(default, int)
                else "a number"
                if isinstance(default, float)
                else "a list"
                if isinstance(default, tuple)
                else f"a {type(default).__name__}"
            )
            raise ConfigError(
                f.name, f"{f.name} = {value!r} must be {kind}, like its default {default!r}"
            )


@dataclass(frozen=True)
class TrainConfig:
    """Every setting of a training run (saved as ``config.json`` beside it)."""

    task: str = "detection"
    """``detection``, ``descent`` or ``landing`` (one network for the whole landing)."""
    textures: str | tuple[str, ...] = "train"
    """Training texture set (``train``, ``water-train``, ``single``, …) or a list of
    texture names, drawn uniformly."""
    texture_weights: dict[str, int] | None = None
    """Name → k: that texture of ``textures`` is drawn k times as often as the others (to
    weight the grounds where the pad is hard to see, ``deckland pad-visibility``)."""
    eval_textures: str | None = None
    """Textures of the periodic evaluation, which also picks the exported weights
    (``model.safetensors`` holds the best evaluated ones). None: the training textures from start
    poses that training never draws (seeds from ``VALIDATION_SEED``), a validation set, so the test
    textures stay unseen until the benchmark."""
    platform: str = "static"
    """Platform during training (the thesis trained marine models on a fixed deck)."""
    marker: str = "mbzirc"
    wind: float = 0.0
    """Mean wind in m/s, with Dryden turbulence and gusts (``deckland.sim.wind``): the sea
    world's air, in training and its evaluations; 0: calm."""
    aerodynamics: bool = False
    """Drag, ground effect and the velocity loop's integral term in calm air too, as in
    every sea test (a wind turns them on anyway)."""
    camera_tier: str | None = None
    """``"real"``: a real camera's frames (``deckland.sim.camera_tier``), as in every sea
    test; None: the renderer's clean frames."""
    gimbal: bool = False
    """The bottom camera on a two-axis gimbal, level whatever the drone's tilt, as in every
    sea test; False: fixed to the body, as the thesis's."""
    range_hz: float | None = None
    """The range finder's readings per second in the sensor history (``range_hz`` of the
    envs), as in every sea test; None: one per macro-step. The networks read frames only,
    so it matters to the evaluations' agents that read the history."""
    steps: int = 100_000
    """Macro-steps (environment transitions) in all."""
    num_envs: int = 8
    """Envs acting in one batch (one forward pass for all)."""
    layout: str = "qlab"
    """Q-network layout: ``qlab``, ``thesis`` or ``nature`` (``deckland.agents.dqn.LAYOUTS``)."""
    hidden: int = HIDDEN
    """Width of the dense layer before the Q-values, which holds nearly all of a model
    file's bytes: a narrower one ships in a smaller file."""
    input_norm: str = "unit"
    """How frames enter the network: ``unit`` ([0, 1], the SPEC's) or ``frame`` (each
    frame standardised, so that a faint pad on a smooth ground is not faint to the
    network; ``deckland.agents.dqn.standardise_frames``)."""
    double: bool = True
    """Double-DQN targets."""
    lr: float = 2.5e-4
    gamma: float = 0.99
    batch_size: int = 32
    target_sync: int = 10_000
    """Macro-steps between target-network syncs (thesis: 10 000 detection, 30 000 descent)."""
    epsilon_start: float = 1.0
    epsilon_end: float = 0.1
    epsilon_decay_steps: int = 500_000
    prefill: int = 10_000
    """Transitions from the pre-fill policy before learning starts."""
    prefill_policy: str = "random"
    """``random`` (the thesis) or ``expert`` (demonstrations of the privileged expert)."""
    expert_noise: float = 0.0
    """Probability of a random action in each expert pre-fill step (wider coverage)."""
    expert_weight: float = 0.0
    """λ of DQfD's large-margin loss on the expert's actions (0: plain DQN). The expert's
    action is recorded for every transition, so with λ > 0 the agent also learns from
    the expert in the states it visits itself."""
    expert_margin: float = 0.8
    """The margin of that loss (DQfD: 0.8)."""
    pretrain_updates: int = 0
    """DQfD's pre-training phase: once the expert pre-fill is in the replay, this many
    updates (the whole loss: TD, large margin, auxiliaries) on those demonstrations alone,
    before the agent first acts. 0: none. Needs ``prefill_policy = "expert"``."""
    pad_weight: float = 0.0
    """Weight of the auxiliary pad-localisation loss (which feature-map cell holds the
    pad; the simulator knows). 0: none, as in the thesis."""
    optimizer: str = "rmsprop"
    """``rmsprop`` (the thesis: decay 0.99, ε 1e-6) or ``adam`` (ε 1.5e-4)."""
    offset_weight: float = 0.0
    """Weight of the auxiliary regression of the pad's body-frame offset from the hidden
    layer. 0: none, as in the thesis."""
    init_from: str | None = None
    """A model file (or shipped model name) whose weights start the run (fine-tuning,
    e.g. a marine model from the land one); None: Glorot initialisation."""
    init_trunk_from: str | None = None
    """A model file or shipped model whose convolutional trunk (``features``) the run starts
    from, as ``deckland pretrain-trunk`` writes one; its layout and input norm must be the
    run's."""
    freeze_trunk: bool = False
    """Keep the trunk's weights fixed (no gradient reaches them): only the dense layers and
    the auxiliary heads learn. Needs a trained trunk (``init_trunk_from`` or ``init_from``)."""
    update_every: int = 4
    """Macro-steps per gradient update."""
    value_bound: float | None = None
    """Clamp bootstrapped values to [−b, b] (the tasks' returns lie in [−1, 1]); None: no
    clamp, as in the thesis (whose Q-max overshot 1 in the descent, its Fig. 5.4)."""
    terminal_timeouts: bool = False
    """Store a time-out as a terminal transition (no bootstrap), so that hovering until the
    step limit is worth its step costs, not the values of the states it hovers over.
    False: bootstrap through time-outs, as the thesis does (the time limit is not part
    of the state)."""
    average_decay: float = 0.0
    """d of the moving average of the weights that is evaluated and exported (θ̄ ← d·θ̄ +
    (1 − d)·θ per update); 0: the raw online weights, as in the thesis."""
    replay: str = "partitioned"
    """``partitioned`` (positive / negative / neutral) or ``uniform``."""
    replay_capacities: tuple[int, int, int] = (20_000, 20_000, 160_000)
    replay_fractions: tuple[float, float, float] = (0.25, 0.25, 0.5)
    uniform_capacity: int = 200_000
    descend_bias: float = 0.0
    """ρ: probability of "descend" among exploratory actions (descent task)."""
    texture_every: int = 50
    """Episodes between texture changes (thesis: 50)."""
    pad_shading: bool = False
    """Training envs give the deck its own look at random each episode (``ImageEffects.
    random_pad_shading``: its shade, a shadow across part of it, dust and wear), so that
    the pad's brightness against the ground is no cue and a worn pad is no stranger;
    evaluations see it plain, as the benchmark does."""
    randomize_images: bool = False
    """Training envs draw each episode's exposure, contrast, gamma, noise and blur
    (``ImageEffects.random``): photometric augmentation of the frames; evaluations see
    them plain."""
    altitude_low: float | None = None
    """Set: training episodes start at a height drawn in [altitude_low, 20 m] (detection),
    so that the net also finds the pad from lower down; evaluations start at 20 m, as the
    headline test does."""
    altitude_low_share: float = 1.0
    """With ``altitude_low``: the share of training episodes that draw their start height
    (the rest start at 20 m), so that a net learning lower heights keeps its main one."""
    start_box: float | None = None
    """Side of the start square in m (None: the task's own; small for sanity checks)."""
    end_height: float | None = None
    """The descent only: the height above the deck it ends at, in m (None: the task's 1.5),
    e.g. 12 for a hierarchy's centring stage from 20 m."""
    end_zone: float | None = None
    """The descent only: the half-side in m inside which its end succeeds (None: 0.75)."""
    eval_every: int = 10_000
    """Macro-steps between evaluations (and so between candidates for ``model.safetensors``)."""
    eval_episodes: int = 42
    checkpoint_every: int = 10_000
    bf16: bool = False
    """bfloat16 autocast for the network where the CPU has AMX (detected when the run
    starts; elsewhere the run falls back to fp32, as bf16 is slower there)."""
    torch_threads: int = 1
    seed: int = 0

    def __post_init__(self) -> None:
        # TOML and config.json give lists; tuples keep a config comparable with the one
        # saved in a checkpoint (resume checks that they are equal).
        for name in ("textures", "eval_textures", "replay_capacities", "replay_fractions"):
            if isinstance(getattr(self, name), list):
                object.__setattr__(self, name, tuple(getattr(self, name)))
        check_field_types(self)
        get_task(self.task, discrete=True)
        # Resolved now, so an unknown name fails at the start, not at the first evaluation.
        for name in ("textures", "eval_textures"):
            if getattr(self, name) is not None:
                try:
                    names = texture_names(getattr(self, name))
                except ValueError as error:
                    raise ConfigError(name, f"{name}: {error}") from None
                held_out = next((n for n in names if _held_out(n)), None)
                if name == "textures" and held_out is not None:
                    raise ConfigError(
                        name,
                        f"textures: {held_out!r} is a validation ground, which training never"
                        " draws; train on wide-train, wide-sea-train or water-train and"
                        " evaluate on the validation sets",
                    )
        for name, check in (("wind", WindConfig), ("camera_tier", camera_tier)):
            try:
                check(getattr(self, name))
            except ValueError as error:
                raise ConfigError(name, f"{name}: {error}") from None
        if self.texture_weights is not None:
            if not isinstance(self.texture_weights, dict):
                raise ValueError(
                    f"texture_weights={self.texture_weights!r} must be a table of names and"
                    ' whole numbers, like texture_weights = {"sand-4" = 3}'
                )
            weights = dict(self.texture_weights)
            bad = {k: v for k, v in weights.items() if not (type(v) is int and v >= 1)}
            if bad:
                raise ValueError(f"texture_weights {bad} must be whole numbers >= 1")
            unknown = sorted(set(weights) - set(texture_names(self.textures)))
            if unknown:
                raise ValueError(
                    f"texture_weights names {unknown}, which are not among the training"
                    f" textures {self.textures!r}; weight textures of that set"
                )
            object.__setattr__(self, "texture_weights", dict(sorted(weights.items())))
        if self.prefill_policy not in ("random", "expert"):
            raise ValueError(
                f"unknown prefill_policy {self.prefill_policy!r}; valid: random, expert"
            )
        if (
            not 0.0 <= self.expert_noise <= 1.0
            or min(self.expert_weight, self.pad_weight, self.offset_weight) < 0
        ):
            raise ValueError(
                "expert_noise must lie in [0, 1]; expert_weight, pad_weight and"
                " offset_weight must be >= 0"
            )
        if self.pretrain_updates < 0 or (
            self.pretrain_updates > 0 and self.prefill_policy != "expert"
        ):
            raise ValueError(
                f"pretrain_updates={self.pretrain_updates} needs to be >= 0, and > 0 only with"
                ' prefill_policy = "expert" (it learns from the demonstrations in the pre-fill)'
            )
        if self.input_norm not in INPUT_NORMS:
            raise ValueError(
                f"unknown input_norm {self.input_norm!r}; valid: {', '.join(INPUT_NORMS)}"
            )
        if self.optimizer not in ("rmsprop", "adam"):
            raise ValueError(f"unknown optimizer {self.optimizer!r}; valid: rmsprop, adam")
        if self.replay not in ("partitioned", "uniform"):
            raise ValueError(f"unknown replay {self.replay!r}; valid: partitioned, uniform")
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f"TrainConfig.{f.name} must be finite, got {value}")
        if self.steps < 1 or self.num_envs < 1 or self.batch_size < 1:
            raise ValueError("steps, num_envs and batch_size must be >= 1")
        if self.hidden < 1:
            raise ConfigError("hidden", f"hidden={self.hidden} must be >= 1 (units, e.g. 64)")
        if not 0.0 < self.altitude_low_share <= 1.0:
            raise ValueError(
                f"altitude_low_share must lie in (0, 1], got {self.altitude_low_share}"
            )
        for name in ("end_height", "end_zone"):
            if getattr(self, name) is not None and self.task != "descent":
                raise ConfigError(
                    name, f'{name} is the descent task\'s; remove it or set task = "descent"'
                )
        if self.freeze_trunk and not (self.init_trunk_from or self.init_from):
            raise ValueError(
                "freeze_trunk needs a trained trunk: set init_trunk_from (deckland"
                " pretrain-trunk writes one) or init_from"
            )
        if not 0.0 <= self.descend_bias < 1.0:
            raise ValueError(f"descend_bias must lie in [0, 1), got {self.descend_bias}")

    def world_kwargs(self) -> dict:
        """The env arguments of the world the run trains and evaluates in (the air, the
        aerodynamics and the camera); none when it is the thesis's world."""
        kwargs = {"wind": self.wind, "aerodynamics": self.aerodynamics}
        kwargs["camera_tier"] = self.camera_tier
        kwargs["gimbal"] = self.gimbal
        kwargs["range_hz"] = self.range_hz
        return {k: v for k, v in kwargs.items() if v not in (0.0, False, None)}

    def evaluation_kwargs(self) -> dict:
        """The env arguments of the run's evaluations: its evaluation textures in its world,
        stage and start box."""
        return dict(
            textures=self.eval_textures or self.training_textures(),
            platform=self.platform,
            marker=self.marker,
            **self.world_kwargs(),
            **self.task_kwargs(),
            start_box=self.start_box,
        )

    def task_kwargs(self) -> dict:
        """The task's own env arguments that the config sets (the descent's end)."""
        kwargs = {"end_height": self.end_height, "end_zone": self.end_zone}
        return {k: v for k, v in kwargs.items() if v is not None}

    @property
    def env_id(self) -> str:
        return TASKS[self.task].env_id

    def training_textures(self) -> str | tuple[str, ...]:
        """What the training envs draw from: ``textures``, with each weighted name repeated
        (k − 1 more times, in rounds in the set's order) so a uniform draw follows the
        weights."""
        if not self.texture_weights:
            return self.textures
        names = texture_names(self.textures)
        extra = [
            name
            for round_ in range(1, max(self.texture_weights.values()))
            for name in names
            if self.texture_weights.get(name, 1) > round_
        ]
        return (*names, *extra)

    def epsilon(self, step: int) -> float:
        frac = min(1.0, step / max(1, self.epsilon_decay_steps))
        return self.epsilon_start + frac * (self.epsilon_end - self.epsilon_start)


PRESETS = {
    # The thesis's hyper-parameters (§5.3): 500k-step ε decay, 10k/30k target sync.
    "thesis": {},
    "thesis-descent": {"target_sync": 30_000, "descend_bias": 0.5},
    # Sized for a 2-core CPU, where an update of the network costs far more than a
    # simulator step: learn as much as possible from each update. DQN from
    # demonstrations (expert pre-fill, large-margin loss on the expert's action in every
    # stored state), an auxiliary pad-localisation loss, Adam, larger batches, a short ε
    # schedule (the expert has already explored), frequent target syncs. fp32: bf16
    # autocast is slower on CPUs without AMX. Against the greedy policy's churn and the
    # overestimation the thesis saw: bootstrapped values bounded to the returns' range,
    # a moving average of the weights, and the best evaluation kept (docs: training).
    "cpu": {
        "optimizer": "adam",
        "lr": 3e-4,
        "prefill": 20_000,
        "prefill_policy": "expert",
        "expert_noise": 0.3,
        "expert_weight": 1.0,
        "pad_weight": 1.0,
        "offset_weight": 1.0,
        "batch_size": 64,
        "update_every": 4,
        "num_envs": 16,
        "epsilon_start": 0.2,
        "epsilon_end": 0.05,
        "epsilon_decay_steps": 20_000,
        "target_sync": 2_000,
        "replay_capacities": (20_000, 20_000, 100_000),
        "average_decay": 0.995,
        "value_bound": 1.0,
        "eval_every": 2_000,
        "eval_episodes": 64,
        "checkpoint_every": 10_000,
        "torch_threads": 2,
    },
}


def read_toml(toml_path: str) -> dict:
    """The settings of a TOML config file, or a one-line error naming the file."""
    path = Path(toml_path)
    if not path.is_file():
        raise ValueError(f"config file {str(path)!r} does not exist")
    try:
        return tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"config file {str(path)!r} is not valid TOML ({error})") from error


def config_from(
    preset: str = "cpu", toml_path: str | None = None, task_required: bool = False, **overrides
) -> TrainConfig:
    """A config from a preset, then a TOML file, then explicit overrides (None: not given).
    ``task_required``: the file or the overrides must name the task (the command line)."""
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r}; valid: {', '.join(PRESETS)}")
    from_file = read_toml(toml_path) if toml_path else {}
    given = {k: v for k, v in overrides.items() if v is not None}
    if "task" in given and "task" in from_file and given["task"] != from_file["task"]:
        raise ValueError(
            f"the command names task {given['task']!r} but {toml_path!r} is a"
            f" {from_file['task']!r} config: leave the task out or use a {given['task']} config"
        )
    task = given.get("task", from_file.get("task"))
    if task_required and task is None:
        raise ValueError(
            "name the task: deckland train detection|descent|landing, or task = ... in --config"
        )
    values = dict(PRESETS[preset])
    if task == "descent" and preset == "thesis":
        values.update(PRESETS["thesis-descent"])
    values.update(from_file)
    values.update(given)
    names = {f.name for f in dataclasses.fields(TrainConfig)}
    unknown = set(values) - names
    if unknown:
        valid = ", ".join(sorted(names))
        where = f"{toml_path}: " if unknown & set(from_file) else ""
        raise ValueError(f"{where}unknown config keys {sorted(unknown)}; valid: {valid}")
    try:
        return TrainConfig(**values)
    except ConfigError as error:
        if error.field in from_file and error.field not in given:
            raise ValueError(f"{toml_path}: {error}") from None
        raise
    except ValueError as error:
        if toml_path:  # a rule between settings: the file and the options together
            raise ValueError(f"{toml_path} (with the command's options): {error}") from None
        raise
