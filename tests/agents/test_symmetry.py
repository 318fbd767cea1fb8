"""Symmetry averaging: move directions agree with the camera, views map back to the original
actions, a one-direction bias evens out."""

import gymnasium as gym
import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="the learning agents need the 'learn' extra")

import deckland  # noqa: E402, F401  (registers the envs)
from deckland.agents.dqn import DQNAgent, QNetwork  # noqa: E402
from deckland.agents.expert import expert_actions  # noqa: E402
from deckland.agents.symmetry import MOVE_DIRECTIONS, SYMMETRIES, symmetric_q  # noqa: E402
from deckland.envs.tasks import DetectionAction  # noqa: E402


def test_move_directions_point_where_the_camera_sees_the_pad():
    """MOVE_DIRECTIONS (the image direction of each move, which the symmetry averaging
    relies on) agrees with the camera: the expert's move towards the pad, from the true
    offset, points from the frame's centre towards the pad's pixel."""
    env = gym.make("deckland/LandmarkDetection-v0")
    checked = 0
    for seed in range(40):
        _, info = env.reset(seed=seed)
        action = int(expert_actions("detection", info["offset"], info["uav_yaw"])[0])
        column, row = np.asarray(info["pad_pixel"], float).reshape(2) - 41.5
        if (
            action == DetectionAction.TRIGGER
            or not np.isfinite(row)
            or max(abs(row), abs(column)) < 3
        ):
            continue
        d_row, d_column = MOVE_DIRECTIONS[action]
        assert d_row * row + d_column * column > 0, (seed, action, row, column)
        checked += 1
    assert checked >= 20


class _PadCentroidQ(torch.nn.Module):
    """Q of a move = how far the image's bright centroid lies in the move's direction: a
    perfectly symmetric policy, so averaging over its turns and mirror images must leave
    its Q-values as they are."""

    n_actions = 5

    def forward(self, obs):
        frame = obs[:, -1].float()
        size = frame.shape[-1]
        coords = torch.arange(size, dtype=torch.float32) - (size - 1) / 2
        mass = frame.sum((1, 2))
        row = (frame.sum(2) * coords).sum(1) / mass
        column = (frame.sum(1) * coords).sum(1) / mass
        moves = [d_row * row + d_column * column for d_row, d_column in MOVE_DIRECTIONS.values()]
        return torch.stack([*moves, torch.full_like(row, 0.5)], 1)


def test_symmetry_averaging_maps_each_view_back_to_the_original_actions():
    net = _PadCentroidQ()
    obs = np.zeros((2, 4, 84, 84), np.uint8)
    obs[0, :, 10:14, 60:64] = 255  # pad up and right: forward and right lead
    obs[1, :, 70:74, 5:9] = 255
    plain = net(torch.as_tensor(obs))
    for symmetry in SYMMETRIES:
        averaged = symmetric_q(net, torch.as_tensor(obs), symmetry)
        torch.testing.assert_close(averaged, plain)
    agent = DQNAgent(net, "detection", symmetry="dihedral")
    assert agent.act(obs[0]) == DetectionAction.FORWARD  # 31 px vs 20 px


def test_symmetry_averaging_evens_out_a_bias_for_one_direction():
    """A net that always prefers 'forward' whatever it sees: averaged over the quarter
    turns every move gets the mean of the four, and the trigger keeps its own value."""
    net = QNetwork(5)
    with torch.no_grad():
        net.head[-1].weight.zero_()
        net.head[-1].bias.copy_(torch.tensor([1.0, 0.0, 0.2, 0.2, 0.5]))
    obs = torch.zeros((1, 4, 84, 84), dtype=torch.uint8)
    q = symmetric_q(net, obs, "rotations")[0]
    torch.testing.assert_close(q, torch.tensor([0.35, 0.35, 0.35, 0.35, 0.5]))
    assert DQNAgent(net, "detection").act(obs[0].numpy()) == DetectionAction.FORWARD
    rotations = DQNAgent(net, "detection", symmetry="rotations")
    assert rotations.act(obs[0].numpy()) == DetectionAction.TRIGGER
    with pytest.raises(ValueError, match="unknown symmetry"):
        DQNAgent(net, "detection", symmetry="mirror")
