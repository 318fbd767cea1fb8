"""The DQN: TD and large-margin targets by hand, network layouts, input norm, weight average,
the trigger margin, pruning dead dense units."""

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="the learning agents need the 'learn' extra")

from deckland.agents.dqn import (  # noqa: E402
    DQNAgent,
    DQNLearner,
    QNetwork,
    keep_units,
    large_margin_loss,
    standardise_frames,
    td_targets,
)
from deckland.agents.replay import Batch  # noqa: E402
from deckland.envs.tasks import DetectionAction  # noqa: E402
from deckland.training.config import TrainConfig  # noqa: E402


def test_vanilla_and_double_targets_by_hand():
    rewards = torch.tensor([1.0, -0.01, -0.01])
    dones = torch.tensor([True, False, False])
    next_target = torch.tensor([[5.0, 1.0], [2.0, 3.0], [4.0, 0.5]])
    next_online = torch.tensor([[0.0, 9.0], [9.0, 0.0], [0.0, 1.0]])
    vanilla = td_targets(rewards, dones, next_target, None, 0.9)
    double = td_targets(rewards, dones, next_target, next_online, 0.9)
    # Vanilla: max of the target net. Double: the target net's value of the online argmax.
    assert torch.allclose(vanilla, torch.tensor([1.0, -0.01 + 0.9 * 3.0, -0.01 + 0.9 * 4.0]))
    assert torch.allclose(double, torch.tensor([1.0, -0.01 + 0.9 * 2.0, -0.01 + 0.9 * 0.5]))
    # Bounded: the bootstrapped value is clamped to [-1, 1] before discounting.
    bounded = td_targets(rewards, dones, next_target, next_online, 0.9, value_bound=1.0)
    assert torch.allclose(bounded, torch.tensor([1.0, -0.01 + 0.9 * 1.0, -0.01 + 0.9 * 0.5]))
    low = td_targets(rewards, dones, -next_target, None, 0.9, value_bound=1.0)
    assert torch.allclose(low, torch.tensor([1.0, -0.01 - 0.9, -0.01 - 0.9 * 0.5]))


def test_large_margin_loss_by_hand():
    q = torch.tensor([[1.0, 0.5, 0.0], [0.0, 2.0, 1.9], [3.0, 0.0, 0.0]])
    expert = torch.tensor([0, 2, -1])  # the third row has no expert action: ignored
    # Row 1: max(1.0, 0.5 + 0.8, 0.8) − 1.0 = 0.3; row 2: max(0.8, 2.8, 1.9) − 1.9 = 0.9.
    loss = large_margin_loss(q, expert, 0.8)
    assert loss.item() == pytest.approx((0.3 + 0.9) / 2)
    assert large_margin_loss(q, torch.tensor([-1, -1, -1]), 0.8).item() == 0.0
    # Once the expert's action leads by the margin, nothing is left to learn.
    assert large_margin_loss(torch.tensor([[2.0, 1.0]]), torch.tensor([0]), 0.8).item() == 0.0


def test_qnetwork_layouts_and_initialisation():
    for layout in ("qlab", "thesis"):
        net = QNetwork(5, layout)
        q = net(torch.zeros(2, 4, 84, 84, dtype=torch.uint8))
        assert q.shape == (2, 5)
        biases = [
            m.bias for m in net.modules() if isinstance(m, (torch.nn.Conv2d, torch.nn.Linear))
        ]
        assert all(torch.count_nonzero(b) == 0 for b in biases)
    with pytest.raises(ValueError, match="qlab"):
        QNetwork(5, "resnet")
    for bad in (0, 64.0):
        with pytest.raises(ValueError, match="hidden must be a whole number of units"):
            QNetwork(5, hidden=bad)


def test_frame_input_norm_ignores_ground_brightness_and_restores_contrast():
    """input_norm="frame": a brighter copy of a scene reaches the layers as the scene does
    (with input_norm="unit", the SPEC's, it is another input), and a fainter one is
    stretched back to the same contrast."""
    rng = np.random.default_rng(0)
    scene = rng.integers(0, 160, (1, 4, 84, 84))
    brighter = scene + 60
    fainter = np.round(scene * 0.5 + 60)  # half the contrast as well
    inputs = [torch.as_tensor(x.astype(np.uint8)) for x in (scene, brighter, fainter)]
    torch.manual_seed(0)
    frame = QNetwork(5, input_norm="frame")
    unit = QNetwork(5)
    unit.load_state_dict(frame.state_dict())
    with torch.no_grad():
        assert torch.allclose(frame(inputs[0]), frame(inputs[1]), atol=1e-5)
        assert not torch.allclose(unit(inputs[0]), unit(inputs[1]), atol=1e-3)
    # Contrast: every frame leaves with standard deviation 0.25, less where the 0.02 floor
    # damps a nearly flat one.
    standardised = standardise_frames(inputs[2].float() / 255)
    assert torch.allclose(standardised.mean(dim=(2, 3)), torch.tensor(0.5), atol=1e-5)
    std = inputs[2].float().div(255).std(dim=(2, 3))
    expected = 0.25 * std / (std + 0.02)
    assert torch.allclose(standardised.std(dim=(2, 3)), expected, rtol=1e-4)
    with pytest.raises(ValueError, match="input_norm"):
        QNetwork(5, input_norm="zscore")
    with pytest.raises(ValueError, match="input_norm"):
        TrainConfig(input_norm="zscore")


def _random_batch(n=8, n_actions=5, seed=0):
    rng = np.random.default_rng(seed)
    return Batch(
        obs=rng.integers(0, 256, (n, 4, 84, 84), dtype=np.uint8),
        actions=rng.integers(0, n_actions, n),
        rewards=rng.uniform(-1, 1, n).astype(np.float32),
        next_obs=rng.integers(0, 256, (n, 4, 84, 84), dtype=np.uint8),
        dones=rng.random(n) < 0.3,
        expert_actions=rng.integers(0, n_actions, n),
        pad_cells=rng.integers(-1, 121, n),
        pad_offsets=rng.normal(size=(n, 2)),
    )


def test_weight_average_moves_by_one_minus_decay_per_update():
    learner = DQNLearner(5, optimizer="adam", expert_weight=1.0, average_decay=0.75)
    before = [p.detach().clone() for p in learner.online.parameters()]
    learner.update(_random_batch())
    after = [p.detach() for p in learner.online.parameters()]
    assert any(not torch.equal(a, b) for a, b in zip(before, after, strict=True))
    for mean, old, new in zip(learner.average.parameters(), before, after, strict=True):
        torch.testing.assert_close(mean, 0.75 * old + 0.25 * new)
    assert learner.policy_network is learner.average
    plain = DQNLearner(5)
    assert plain.average is None and plain.policy_network is plain.online
    with pytest.raises(ValueError, match="average_decay"):
        DQNLearner(5, average_decay=1.0)


def test_final_margin_holds_back_a_trigger_the_net_is_not_sure_of():
    """With final_margin the last action (the trigger) needs a Q-value lead of at least the
    margin over the best other action; without it the agent is plainly greedy."""
    net = QNetwork(5)
    last = net.head[-1]
    with torch.no_grad():
        last.weight.zero_()
        last.bias.copy_(torch.tensor([0.5, 0.1, 0.0, 0.0, 0.7]))  # trigger leads by 0.2
    obs = np.zeros((4, 84, 84), np.uint8)
    trigger, forward = DetectionAction.TRIGGER, DetectionAction.FORWARD
    assert DQNAgent(net, "detection").act(obs) == trigger
    assert DQNAgent(net, "detection", final_margin=0.1).act(obs) == trigger
    # The best move instead:
    assert DQNAgent(net, "detection", final_margin=0.3).act(obs) == forward
    with pytest.raises(ValueError, match="final_margin"):
        DQNAgent(net, "detection", final_margin=-1.0)


def test_keep_units_gives_the_same_q_values_without_the_units_that_never_fire():
    torch.manual_seed(0)
    network = QNetwork(5).eval()
    with torch.no_grad():
        network.head[1].bias[::2] = -1e6  # every other unit can never fire
        network.head[3].bias.uniform_(-1, 1)
        frames = torch.randint(0, 256, (8, 4, 84, 84), dtype=torch.uint8)
        live = (network.head[:3](network.feature_maps(frames)) > 0).any(0).nonzero()[:, 0]
        assert 0 < len(live) <= 256
        smaller = keep_units(network, live)
        assert smaller.hidden == len(live)
        assert torch.allclose(smaller(frames), network(frames), atol=1e-5)
        # Dropping one unit that fires changes them: the check can fail.
        assert not torch.allclose(keep_units(network, live[1:])(frames), network(frames))
