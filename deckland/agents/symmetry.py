"""Averaging a Q-network over the camera frame's symmetries (turns and mirror images).

The tasks look the same turned or mirrored (random pad yaw and drone start, the same
moves along both body axes), so the true Q-function is invariant under those symmetries;
a trained net is only roughly so, and averaging its views is an ensemble with no extra
weights. Each view's moves are mapped back to the original frame's actions.
"""

from __future__ import annotations

import functools

import numpy as np
import torch
from torch import nn

from deckland.envs.tasks import MOVES

MOVE_DIRECTIONS = dict(zip(MOVES, ((-1, 0), (1, 0), (0, -1), (0, 1)), strict=True))
"""Image direction (row, column) of each lateral move (forward, backward, left, right) in
every task: the bottom camera's rows run along body backward and its columns along body right
(``deckland.sim.camera``), so a forward move brings the ground at the top of the frame to
its centre. The other actions (trigger, stop, descend, land) do not move sideways."""

SYMMETRIES = {
    # (transpose, flip rows, flip columns), applied in that order.
    "none": ((False, False, False),),
    "rotations": (
        (False, False, False),
        (True, False, True),
        (False, True, True),
        (True, True, False),
    ),
    "dihedral": tuple(
        (t, r, c) for t in (False, True) for r in (False, True) for c in (False, True)
    ),
}
"""Groups of image symmetries for :func:`symmetric_q`: the identity alone, the four
quarter turns, or those and their mirror images (the square frame's eight symmetries)."""


def _move_permutation(transform: tuple[bool, bool, bool], n_actions: int) -> np.ndarray:
    """``p[a]``: the action in the transformed frame that does what ``a`` does in the
    original one."""
    transpose, flip_rows, flip_columns = transform
    permutation = list(range(n_actions))
    direction_to_move = {direction: move for move, direction in MOVE_DIRECTIONS.items()}
    for action, (row, column) in MOVE_DIRECTIONS.items():
        if transpose:
            row, column = column, row
        if flip_rows:
            row = -row
        if flip_columns:
            column = -column
        permutation[action] = int(direction_to_move[(row, column)])
    return np.array(permutation)


@functools.cache
def _view_permutations(symmetry: str, n_actions: int) -> torch.Tensor:
    """(views, actions): row k is :func:`_move_permutation` of the group's k-th view,
    built once per group, not at every step."""
    return torch.as_tensor(
        np.stack([_move_permutation(t, n_actions) for t in SYMMETRIES[symmetry]])
    )


def transform_frames(frames: torch.Tensor, transform: tuple[bool, bool, bool]) -> torch.Tensor:
    """``frames`` (…, h, w) under one of SYMMETRIES' transforms."""
    transpose, flip_rows, flip_columns = transform
    if transpose:
        frames = frames.transpose(-1, -2)
    dims = [d for d, flip in ((-2, flip_rows), (-1, flip_columns)) if flip]
    return frames.flip(dims) if dims else frames


def symmetric_q(network: nn.Module, obs: torch.Tensor, symmetry: str = "none") -> torch.Tensor:
    """Q-values (n, actions) of ``obs`` (n, frames, h, w) averaged over the frame's
    ``symmetry`` group: each transformed frame's Q-values are mapped back to the original
    frame's actions (a left move in a mirrored frame is a right move here)."""
    if symmetry not in SYMMETRIES:
        raise ValueError(f"unknown symmetry {symmetry!r}; valid: {', '.join(SYMMETRIES)}")
    transforms = SYMMETRIES[symmetry]
    if len(transforms) == 1:
        return network(obs)
    n = obs.shape[0]
    q = network(torch.cat([transform_frames(obs, t) for t in transforms]))
    q = q.view(len(transforms), n, -1)  # (views, n, actions)
    permutations = _view_permutations(symmetry, q.shape[-1])
    index = permutations[:, None, :].expand(-1, n, -1)
    return torch.gather(q, 2, index).mean(0)
