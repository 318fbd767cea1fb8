"""Deep Q-network of QLaB (thesis §3.7, §5.2): the network, the (double) DQN update, the agent.

PyTorch is an optional dependency (``pip install deckland[learn]``); importing this
module without it raises an ImportError that says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

try:
    import torch
    from torch import nn
except ImportError as error:  # pragma: no cover - exercised only without the extra
    raise ImportError(
        "the learning agents need PyTorch: pip install 'deckland[learn]'"
        " (bash scripts/setup.sh learn installs the CPU build)"
    ) from error

LAYOUTS = {
    # (out channels, kernel, stride) per conv layer.
    "qlab": ((32, 8, 4), (64, 4, 2), (64, 3, 1)),
    "thesis": ((32, 4, 2), (64, 4, 2), (64, 3, 1)),
}


def _same_padding(size: int, kernel: int, stride: int) -> tuple[int, int, int]:
    """TensorFlow's SAME padding (as QLaB used): output size and (before, after) padding."""
    out = math.ceil(size / stride)
    total = max((out - 1) * stride + kernel - size, 0)
    return out, total // 2, total - total // 2


class QNetwork(nn.Module):
    """(4, 84, 84) uint8 → one Q-value per action. Glorot-uniform weights, zero biases."""

    def __init__(
        self, n_actions: int, layout: str = "qlab", frames: int = 4, size: int = 84
    ) -> None:
        super().__init__()
        if layout not in LAYOUTS:
            raise ValueError(f"unknown network layout {layout!r}; valid: {', '.join(LAYOUTS)}")
        self.n_actions = n_actions
        self.layout = layout
        layers: list[nn.Module] = []
        channels = frames
        for out_channels, kernel, stride in LAYOUTS[layout]:
            size, before, after = _same_padding(size, kernel, stride)
            layers += [
                nn.ZeroPad2d((before, after, before, after)),
                nn.Conv2d(channels, out_channels, kernel, stride),
                nn.ReLU(),
            ]
            channels = out_channels
        self.features = nn.Sequential(*layers, nn.Flatten())
        self.head = nn.Sequential(
            nn.Linear(channels * size * size, 512), nn.ReLU(), nn.Linear(512, n_actions)
        )
        for module in self.modules():
            if isinstance(module, (nn.Conv2d, nn.Linear)):
                nn.init.xavier_uniform_(module.weight)
                nn.init.zeros_(module.bias)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.head(self.features(obs.float() * (1.0 / 255.0)))


def td_targets(
    rewards: torch.Tensor,
    dones: torch.Tensor,
    next_q_target: torch.Tensor,
    next_q_online: torch.Tensor | None,
    gamma: float,
) -> torch.Tensor:
    """r + γ·Q(s', a*; θ⁻)·(1 − done), a* = argmax Q(s'; θ) (double) or argmax Q(s'; θ⁻)."""
    if next_q_online is None:
        best = next_q_target.max(dim=1).values
    else:
        choice = next_q_online.argmax(dim=1, keepdim=True)
        best = next_q_target.gather(1, choice).squeeze(1)
    return rewards + gamma * best * (1.0 - dones.float())


@dataclass
class UpdateStats:
    loss: float
    q_max: float


class DQNLearner:
    """Online and target networks, RMSProp (lr 2.5e-4, decay 0.99, ε 1e-6), Huber TD loss."""

    def __init__(
        self,
        n_actions: int,
        layout: str = "qlab",
        lr: float = 2.5e-4,
        gamma: float = 0.99,
        double: bool = True,
        bf16: bool = False,
        device: str = "cpu",
    ) -> None:
        self.device = torch.device(device)
        self.online = QNetwork(n_actions, layout).to(self.device)
        self.target = QNetwork(n_actions, layout).to(self.device)
        self.target.load_state_dict(self.online.state_dict())
        self.target.requires_grad_(False)
        self.optimizer = torch.optim.RMSprop(self.online.parameters(), lr=lr, alpha=0.99, eps=1e-6)
        self.gamma = gamma
        self.double = double
        self.bf16 = bf16
        self.n_actions = n_actions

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
            targets = td_targets(rewards, dones, next_target, next_online, self.gamma)
        with self._autocast():
            q = self.online(obs).float()
        chosen = q.gather(1, actions.unsqueeze(1)).squeeze(1)
        loss = nn.functional.smooth_l1_loss(chosen, targets)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        return UpdateStats(float(loss.detach()), float(q.detach().max()))

    def sync_target(self) -> None:
        self.target.load_state_dict(self.online.state_dict())


class DQNAgent:
    """A trained Q-network behind the common ``Agent`` interface (greedy, or ε-greedy)."""

    def __init__(self, network: QNetwork, epsilon: float = 0.0, seed: int = 0) -> None:
        self.network = network.eval()
        self.epsilon = epsilon
        self.rng = np.random.default_rng(seed)

    def reset(self) -> None:
        pass

    def act(self, observation: np.ndarray) -> int:
        if self.epsilon > 0 and self.rng.random() < self.epsilon:
            return int(self.rng.integers(self.network.n_actions))
        with torch.no_grad():
            q = self.network(torch.as_tensor(observation[None]))
        return int(q.argmax(dim=1)[0])
