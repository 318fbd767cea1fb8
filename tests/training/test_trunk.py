"""Supervised trunk pre-training: the trunk it writes loads into a run's Q-network, a
frozen trunk receives no gradient while the rest learns, and mismatches are refused."""

import pytest

pytest.importorskip("torch", reason="training needs the 'learn' extra")

import torch  # noqa: E402

from deckland.training.state import new_state  # noqa: E402
from deckland.training.trunk import labelled_frames, pretrain_trunk  # noqa: E402

from .runs import tiny  # noqa: E402


@pytest.fixture(scope="module")
def trunk(tmp_path_factory):
    path = tmp_path_factory.mktemp("trunk") / "trunk.safetensors"
    result = pretrain_trunk(tiny(), path, frames=40, updates=3, batch_size=8, progress=False)
    assert result["frames"] == 40 and 0.0 <= result["held_out_accuracy"] <= 1.0
    return path


def test_labelled_frames_carry_the_pad_cell_of_each_frame():
    obs, cells = labelled_frames(tiny(), 12, progress=False)
    assert obs.shape == (12, 4, 84, 84) and cells.shape == (12,)
    assert ((cells >= -1) & (cells < 11 * 11)).all() and (cells >= 0).any()


def test_a_pretrained_trunk_loads_into_the_q_network(trunk):
    from deckland.agents.serialization import load_network

    saved = load_network(trunk).features.state_dict()
    learner = new_state(tiny(init_trunk_from=str(trunk))).learner
    for net in (learner.online, learner.target, learner.average):
        for name, weight in net.features.state_dict().items():
            # The file is fp16: the run's fp32 weights are its values, exactly.
            assert torch.equal(weight, saved[name].float()), name
    fresh = new_state(tiny()).learner.online.features.state_dict()
    assert not all(torch.equal(fresh[k], saved[k].float()) for k in fresh)


def test_a_frozen_trunk_receives_no_gradient_while_the_head_learns(trunk):
    state = new_state(tiny(init_trunk_from=str(trunk), freeze_trunk=True))
    learner = state.learner
    trunk_before = [p.detach().clone() for p in learner.online.features.parameters()]
    head_before = [p.detach().clone() for p in learner.online.head.parameters()]
    from deckland.agents.replay import Batch

    n = 8
    obs = torch.randint(0, 255, (n, 4, 84, 84), dtype=torch.uint8).numpy()
    batch = Batch(obs, [0] * n, [1.0] * n, obs, [True] * n, [0] * n, [3] * n, [[0.0, 0.0]] * n)
    learner.update(batch)
    for p, before in zip(learner.online.features.parameters(), trunk_before, strict=True):
        assert p.grad is None and torch.equal(p, before)
    head = zip(learner.online.head.parameters(), head_before, strict=True)
    assert any(not torch.equal(p, b) for p, b in head)


def test_a_trunk_of_another_layout_or_a_frozen_random_one_is_refused(trunk):
    with pytest.raises(ValueError, match="layout 'qlab' and this run 'nature'"):
        new_state(tiny(init_trunk_from=str(trunk), layout="nature"))
    with pytest.raises(ValueError, match="freeze_trunk needs a trained trunk"):
        tiny(freeze_trunk=True)
    with pytest.raises(ValueError, match="make one with deckland pretrain-trunk"):
        new_state(tiny(init_trunk_from="missing.safetensors"))
