"""Deep Q-network of QLaB (thesis §3.7, §5.2): the network, the (double) DQN update, the agent.

PyTorch is an optional dependency (``pip install deckland[learn]``); importing this
module without it raises an ImportError that says so.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

try:
    import torch
    from torch import nn
except ImportError as error:  # pragma: no cover - exercised only without the extra
    # Still a ModuleNotFoundError of "torch", so the CLI names the extra as for any import.
    raise ModuleNotFoundError(
        "the learning agents need PyTorch: pip install 'deckland[learn]'"
        " (bash scripts/setup.sh learn installs the CPU build)",
        name="torch",
    ) from error

from deckland import hardware
from deckland.agents.base import HIDDEN, INPUT_NORMS
from deckland.agents.symmetry import SYMMETRIES, symmetric_q
from deckland.envs.tasks import get_task

LAYOUTS = {
    # (out channels, kernel, stride) per conv layer.
    "qlab": ((32, 8, 4), (64, 4, 2), (64, 3, 1)),
    "thesis": ((32, 4, 2), (64, 4, 2), (64, 3, 1)),
    "nature": ((32, 8, 4), (64, 4, 2), (64, 3, 1)),
}
VALID_PADDING = frozenset({"nature"})
"""Layouts whose convolutions pad nothing (Mnih et al. 2015: 84 → 20 → 9 → 7, so the
first dense layer takes 3136 inputs, not the 7744 of QLaB's SAME-padded 11 × 11 maps)."""

FRAME_STD_FLOOR = 0.02
"""Added to a frame's standard deviation (in [0, 1] units) so that a nearly flat frame is
not blown up into noise."""


def standardise_frames(x: torch.Tensor) -> torch.Tensor:
    """(n, frames, h, w) in [0, 1] → each frame at mean 0.5, standard deviation 0.25.

    Why: from 20 m the pad is ~4 pixels across, and on smooth, bright grounds (sand,
    paving) its mean brightness matches the ground's, so all that shows is a faint pattern
    a few grey levels deep. With [0, 1] inputs that pattern is as faint for the first
    layer; standardised, it has the same amplitude on a smooth ground as on a busy one.
    """
    mean = x.mean(dim=(2, 3), keepdim=True)
    std = x.std(dim=(2, 3), keepdim=True)
    return (x - mean) / (std + FRAME_STD_FLOOR) * 0.25 + 0.5


def _same_padding(size: int, kernel: int, stride: int) -> tuple[int, int, int]:
    """TensorFlow's SAME padding (as QLaB used): output size and (before, after) padding."""
    out = math.ceil(size / stride)
    total = max((out - 1) * stride + kernel - size, 0)
    return out, total // 2, total - total // 2


class QNetwork(nn.Module):
    """(4, 84, 84) uint8 → one Q-value per action. Glorot-uniform weights, zero biases."""

    def __init__(
        self,
        n_actions: int,
        layout: str = "qlab",
        frames: int = 4,
        size: int = 84,
        input_norm: str = "unit",
        hidden: int = HIDDEN,
    ) -> None:
        super().__init__()
        if layout not in LAYOUTS:
            raise ValueError(f"unknown network layout {layout!r}; valid: {', '.join(LAYOUTS)}")
        if input_norm not in INPUT_NORMS:
            raise ValueError(f"unknown input_norm {input_norm!r}; valid: {', '.join(INPUT_NORMS)}")
        if not isinstance(hidden, numbers.Integral) or isinstance(hidden, bool) or hidden < 1:
            raise ValueError(f"hidden must be a whole number of units >= 1, got {hidden!r}")
        self.n_actions = n_actions
        self.hidden = hidden = int(hidden)
        self.layout = layout
        self.input_norm = input_norm
        layers: list[nn.Module] = []
        channels = frames
        for out_channels, kernel, stride in LAYOUTS[layout]:
            if layout in VALID_PADDING:
                size, before, after = (size - kernel) // stride + 1, 0, 0
            else:
                size, before, after = _same_padding(size, kernel, stride)
            layers += [
                nn.ZeroPad2d((before, after, before, after)),
                nn.Conv2d(channels, out_channels, kernel, stride),
                nn.ReLU(),
            ]
            channels = out_channels
        self.features = nn.Sequential(*layers)
        self.feature_channels = channels
        self.grid = size
        """Side of the last conv layer's feature map (11 for QLaB's layout)."""
        self.head = nn.Sequential(
            nn.Flatten(),
            nn.Linear(channels * size * size, hidden),
            nn.ReLU(),
            nn.Linear(hidden, n_actions),
        )
        for module in self.modules():
            if isinstance(module, (nn.Conv2d, nn.Linear)):
                nn.init.xavier_uniform_(module.weight)
                nn.init.zeros_(module.bias)

    def feature_maps(self, obs: torch.Tensor) -> torch.Tensor:
        """The last conv layer's maps (n, C, grid, grid) of uint8 observations."""
        x = obs.float() * (1.0 / 255.0)
        if self.input_norm == "frame":
            x = standardise_frames(x)
        return self.features(x)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.head(self.feature_maps(obs))


def keep_units(network: QNetwork, keep: torch.Tensor) -> QNetwork:
    """``network`` with only the dense units ``keep`` (indices): the same Q-values on every
    frame where the others do not fire (their ReLU is 0 there)."""
    smaller = QNetwork(network.n_actions, network.layout, input_norm=network.input_norm,
                       hidden=len(keep))  # fmt: skip
    smaller.features.load_state_dict(network.features.state_dict())
    with torch.no_grad():
        smaller.head[1].weight.copy_(network.head[1].weight[keep])
        smaller.head[1].bias.copy_(network.head[1].bias[keep])
        smaller.head[3].weight.copy_(network.head[3].weight[:, keep])
        smaller.head[3].bias.copy_(network.head[3].bias)
    return smaller.eval()


def widened_weights(network: QNetwork, wider: QNetwork) -> dict[str, torch.Tensor]:
    """``wider``'s weights with ``network``'s trunk and dense units in place of its first
    ones, and the other units' output weights at 0: ``network``'s Q-values, with room to
    learn more. Why: a pruned net fine-tunes at the full width."""
    same = ("n_actions", "layout", "input_norm")
    if any(getattr(wider, a) != getattr(network, a) for a in same) or wider.hidden < network.hidden:
        raise ValueError(
            f"widened_weights needs a net as wide or wider, of the same {', '.join(same)}"
        )
    units = network.hidden
    state = {name: tensor.clone() for name, tensor in wider.state_dict().items()}
    state.update({f"features.{k}": v for k, v in network.features.state_dict().items()})
    state["head.1.weight"][:units] = network.head[1].weight
    state["head.1.bias"][:units] = network.head[1].bias
    state["head.3.weight"][:, :units] = network.head[3].weight
    state["head.3.weight"][:, units:] = 0.0
    state["head.3.bias"][:] = network.head[3].bias
    return state


def pad_cells(pad_pixel: np.ndarray, grid: int, image_size: int = 84) -> np.ndarray:
    """Index (row · grid + column) of the feature-map cell holding the pad centre, per row
    of (column, row) pixels; −1 where the pad centre is outside the image (or NaN)."""
    pixel = np.asarray(pad_pixel, np.float64).reshape(-1, 2)
    inside = np.all(np.isfinite(pixel) & (pixel >= -0.5) & (pixel < image_size - 0.5), axis=1)
    cell = np.floor((np.nan_to_num(pixel) + 0.5) * grid / image_size).astype(np.int64)
    cell = np.clip(cell, 0, grid - 1)
    return np.where(inside, cell[:, 1] * grid + cell[:, 0], -1)


OFFSET_SCALE = 5.0
"""Metres per unit of the offset regression (offsets of the tasks span about ±10 m)."""


def td_targets(
    rewards: torch.Tensor,
    dones: torch.Tensor,
    next_q_target: torch.Tensor,
    next_q_online: torch.Tensor | None,
    gamma: float,
    value_bound: float | None = None,
) -> torch.Tensor:
    """r + γ·Q(s', a*; θ⁻)·(1 − done), a* = argmax Q(s'; θ) (double) or argmax Q(s'; θ⁻).

    ``value_bound`` b: the bootstrapped Q(s', a*) is clamped to [−b, b], the range any
    return of the task lies in (rewards ±1 at the end, −0.01 a step), so an overestimated
    next state cannot lift its predecessors above what is achievable.
    """
    if next_q_online is None:
        best = next_q_target.max(dim=1).values
    else:
        choice = next_q_online.argmax(dim=1, keepdim=True)
        best = next_q_target.gather(1, choice).squeeze(1)
    if value_bound is not None:
        best = best.clamp(-value_bound, value_bound)
    return rewards + gamma * best * (1.0 - dones.float())


def large_margin_loss(q: torch.Tensor, expert: torch.Tensor, margin: float) -> torch.Tensor:
    """DQfD's supervised loss: max_a [Q(s,a) + margin·(a ≠ a_E)] − Q(s,a_E), mean over rows
    with an expert action (``expert`` ≥ 0); zero when there are none.

    It pushes the expert's action above every other by ``margin`` and is zero once it is.
    """
    labelled = expert >= 0
    if not bool(labelled.any()):
        return q.sum() * 0.0
    q, expert = q[labelled], expert[labelled]
    penalty = torch.full_like(q, margin)
    penalty.scatter_(1, expert.unsqueeze(1), 0.0)
    return ((q + penalty).max(dim=1).values - q.gather(1, expert.unsqueeze(1)).squeeze(1)).mean()


@dataclass
class UpdateStats:
    loss: float
    q_max: float
    expert_loss: float = 0.0
    pad_loss: float = 0.0
    offset_loss: float = 0.0


class DQNLearner:
    """Online and target networks, RMSProp (lr 2.5e-4, decay 0.99, ε 1e-6), Huber TD loss.

    With ``expert_weight`` > 0 the loss adds ``expert_weight`` × the large-margin loss on
    the batch's expert actions (DQN from demonstrations, Hester et al. 2018). With
    ``pad_weight`` > 0 it adds an auxiliary task: a 1×1 conv on the last feature maps
    names the cell that holds the pad (cross-entropy over the cells). The pad is a 3–4 px
    blob from 20 m; without this dense signal the features collapse to the action prior
    for thousands of updates. With ``offset_weight`` > 0 a linear head on the dense layer's
    units regresses the pad's body-frame offset (m / ``OFFSET_SCALE``, Huber): the expert's
    choice hangs on that offset to within a pixel (the 1.5 m zone is 3.7 px from 20 m),
    finer than the 11 × 11 cells tell. Auxiliary heads are training-only: models leave
    them out.
    ``optimizer``: ``rmsprop`` (the thesis's) or ``adam``.

    With ``average_decay`` d > 0 the learner also keeps ``average``, an exponential moving
    average of the online weights (θ̄ ← d·θ̄ + (1 − d)·θ after every update; Polyak
    averaging). The greedy policy of the raw weights churns, because "descend" and "move"
    sit within a few hundredths of each other and one update flips the choice everywhere;
    the average moves slowly, so evaluations and exported models use it.
    """

    def __init__(
        self,
        n_actions: int,
        layout: str = "qlab",
        lr: float = 2.5e-4,
        gamma: float = 0.99,
        double: bool = True,
        bf16: bool = False,
        device: str = "cpu",
        expert_weight: float = 0.0,
        expert_margin: float = 0.8,
        pad_weight: float = 0.0,
        optimizer: str = "rmsprop",
        offset_weight: float = 0.0,
        average_decay: float = 0.0,
        value_bound: float | None = None,
        input_norm: str = "unit",
        hidden: int = HIDDEN,
    ) -> None:
        if not 0.0 <= average_decay < 1.0:
            raise ValueError(f"average_decay must lie in [0, 1), got {average_decay}")
        self.device = torch.device(device)

        def network() -> QNetwork:
            return QNetwork(n_actions, layout, input_norm=input_norm, hidden=hidden).to(self.device)

        self.online = network()
        self.target = network()
        self.target.load_state_dict(self.online.state_dict())
        self.target.requires_grad_(False)
        self.average_decay = average_decay
        self.value_bound = value_bound
        self.average = None
        if average_decay > 0:
            self.average = network()
            self.average.load_state_dict(self.online.state_dict())
            self.average.requires_grad_(False)
        self.pad_head = nn.Conv2d(self.online.feature_channels, 1, 1).to(self.device)
        self.offset_head = nn.Linear(self.online.head[-1].in_features, 2).to(self.device)
        parameters = [
            *self.online.parameters(),
            *self.pad_head.parameters(),
            *self.offset_head.parameters(),
        ]
        if optimizer == "rmsprop":
            self.optimizer = torch.optim.RMSprop(parameters, lr=lr, alpha=0.99, eps=1e-6)
        elif optimizer == "adam":
            # eps as in Rainbow/Dopamine: large enough not to blow up rare-gradient weights.
            self.optimizer = torch.optim.Adam(parameters, lr=lr, eps=1.5e-4)
        else:
            raise ValueError(f"unknown optimizer {optimizer!r}; valid: rmsprop, adam")
        self.gamma = gamma
        self.double = double
        # bf16 autocast only pays on a CPU with AMX (several times slower without, where
        # it runs emulated): on any other CPU, or on a GPU, it falls back to fp32.
        self.bf16 = bool(bf16) and self.device.type == "cpu" and hardware.has_amx()
        self.n_actions = n_actions
        self.expert_weight = expert_weight
        self.expert_margin = expert_margin
        self.pad_weight = pad_weight
        self.offset_weight = offset_weight

    def _autocast(self):
        return torch.autocast(self.device.type, dtype=torch.bfloat16, enabled=self.bf16)

    def q_values(self, obs: np.ndarray) -> np.ndarray:
        with torch.no_grad(), self._autocast():
            q = self.online(torch.as_tensor(obs, device=self.device))
        return q.float().cpu().numpy()

    def update(self, batch) -> UpdateStats:
        obs = torch.as_tensor(batch.obs, device=self.device)
        next_obs = torch.as_tensor(batch.next_obs, device=self.device)
        actions = torch.as_tensor(batch.actions, device=self.device)
        rewards = torch.as_tensor(batch.rewards, device=self.device)
        dones = torch.as_tensor(batch.dones, device=self.device)
        with torch.no_grad(), self._autocast():
            next_target = self.target(next_obs).float()
            next_online = self.online(next_obs).float() if self.double else None
            targets = td_targets(
                rewards, dones, next_target, next_online, self.gamma, self.value_bound
            )
        with self._autocast():
            maps = self.online.feature_maps(obs)
            hidden = self.online.head[:-1](maps)
            q = self.online.head[-1](hidden).float()
        chosen = q.gather(1, actions.unsqueeze(1)).squeeze(1)
        td_loss = nn.functional.smooth_l1_loss(chosen, targets)
        loss = td_loss
        expert_loss = torch.zeros(())
        if self.expert_weight > 0:
            expert = torch.as_tensor(batch.expert_actions, device=self.device)
            expert_loss = large_margin_loss(q, expert, self.expert_margin)
            loss = loss + self.expert_weight * expert_loss
        pad_loss = torch.zeros(())
        cells = torch.as_tensor(batch.pad_cells, device=self.device)
        if self.pad_weight > 0 and bool((cells >= 0).any()):
            with self._autocast():
                logits = self.pad_head(maps).flatten(1).float()
            pad_loss = nn.functional.cross_entropy(logits, cells, ignore_index=-1)
            loss = loss + self.pad_weight * pad_loss
        offset_loss = torch.zeros(())
        if self.offset_weight > 0:
            target = torch.as_tensor(batch.pad_offsets, device=self.device) / OFFSET_SCALE
            known = torch.isfinite(target).all(dim=1)
            if bool(known.any()):
                with self._autocast():
                    predicted = self.offset_head(hidden[known]).float()
                offset_loss = nn.functional.smooth_l1_loss(predicted, target[known])
                loss = loss + self.offset_weight * offset_loss
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        if self.average is not None:
            with torch.no_grad():
                pairs = zip(self.average.parameters(), self.online.parameters(), strict=True)
                for mean, weight in pairs:
                    mean.lerp_(weight, 1.0 - self.average_decay)
        return UpdateStats(
            float(td_loss.detach()),
            float(q.detach().max()),
            float(expert_loss.detach()),
            float(pad_loss.detach()),
            float(offset_loss.detach()),
        )

    def sync_target(self) -> None:
        self.target.load_state_dict(self.online.state_dict())

    def reset_weights(self, state_dict: dict) -> None:
        """Start from given weights: online, target and average alike (fine-tuning)."""
        self.online.load_state_dict(state_dict)
        self.sync_target()
        if self.average is not None:
            self.average.load_state_dict(state_dict)

    @property
    def policy_network(self) -> QNetwork:
        """The weights to evaluate and export: the average when one is kept."""
        return self.online if self.average is None else self.average


class DQNAgent:
    """A trained Q-network behind the common ``Agent`` interface (greedy, or ε-greedy).

    ``task``: the task the network plays (``detection``, ``descent``, ``landing``); it
    names the env (``env_id``) and the action that ends the task.

    ``final_margin``: that final action (detection's trigger, descent's descend,
    Landing-v0's land) is taken only when its Q-value beats the best other action's by at
    least this much, else that other action. Why: a trigger ends the episode, and a wrong
    one is a failure, while one more move costs 0.01; the greedy choice triggers as soon
    as the net is slightly more sure than not. 0 is the plain greedy policy.

    ``symmetry``: act on the Q-values averaged over the frame's turns and mirror images
    (see :func:`deckland.agents.symmetry.symmetric_q`); ``none`` is the net alone.
    """

    def __init__(
        self,
        network: QNetwork,
        task: str,
        epsilon: float = 0.0,
        seed: int = 0,
        final_margin: float = 0.0,
        symmetry: str = "none",
    ) -> None:
        spec = get_task(task, discrete=True)
        if network.n_actions != spec.n_actions:
            raise ValueError(
                f"the network has {network.n_actions} actions but task {task!r} has"
                f" {spec.n_actions}: it was trained for another task"
            )
        if not (math.isfinite(final_margin) and final_margin >= 0):
            raise ValueError(f"final_margin must be a finite number >= 0, got {final_margin}")
        if symmetry not in SYMMETRIES:
            raise ValueError(f"unknown symmetry {symmetry!r}; valid: {', '.join(SYMMETRIES)}")
        self.network = network.eval()
        self.task = task
        self.env_id = spec.env_id
        self.final_action = int(spec.final_action)
        self.epsilon = epsilon
        self.final_margin = final_margin
        self.symmetry = symmetry
        self.rng = np.random.default_rng(seed)

    def reset(self) -> None:
        pass

    def act(self, observation: np.ndarray) -> int:
        if self.epsilon > 0 and self.rng.random() < self.epsilon:
            return int(self.rng.integers(self.network.n_actions))
        with torch.no_grad():
            q = symmetric_q(self.network, torch.as_tensor(observation[None]), self.symmetry)[0]
        action = int(q.argmax())
        if action == self.final_action and self.final_margin > 0:
            others = q.clone()
            others[self.final_action] = -math.inf
            best_other = int(others.argmax())
            if q[self.final_action] - q[best_other] < self.final_margin:
                return best_other
        return action
