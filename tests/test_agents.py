"""Learning agents: targets, partitioned replay, train → save → load → evaluate, resume."""

import json

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="the learning agents need the 'learn' extra")

from deckland.agents.dqn import (  # noqa: E402
    MOVE_DIRECTIONS,
    SYMMETRIES,
    DQNAgent,
    QNetwork,
    standardise_frames,
    symmetric_q,
    td_targets,
)
from deckland.agents.replay import PartitionedReplay, ReplayBuffer  # noqa: E402
from deckland.agents.train import (  # noqa: E402
    TrainConfig,
    config_from,
    export_model,
    load_checkpoint,
    load_network,
    train,
)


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
    from deckland.agents.dqn import large_margin_loss

    q = torch.tensor([[1.0, 0.5, 0.0], [0.0, 2.0, 1.9], [3.0, 0.0, 0.0]])
    expert = torch.tensor([0, 2, -1])  # the third row has no expert action: ignored
    # Row 1: max(1.0, 0.5 + 0.8, 0.8) − 1.0 = 0.3; row 2: max(0.8, 2.8, 1.9) − 1.9 = 0.9.
    loss = large_margin_loss(q, expert, 0.8)
    assert loss.item() == pytest.approx((0.3 + 0.9) / 2)
    assert large_margin_loss(q, torch.tensor([-1, -1, -1]), 0.8).item() == 0.0
    # Once the expert's action leads by the margin, nothing is left to learn.
    assert large_margin_loss(torch.tensor([[2.0, 1.0]]), torch.tensor([0]), 0.8).item() == 0.0


def test_expert_moves_along_the_larger_body_offset_and_finishes_inside():
    from deckland.agents.expert import expert_actions

    # Yaw 90°: the body x axis points along world +y, body y along world −x.
    yaw = np.full(4, np.pi / 2)
    offset = np.array([[0.0, 5.0, -20], [0.0, -5.0, -20], [-5.0, 0.0, -20], [5.0, 0.0, -20]])
    assert expert_actions("detection", offset, yaw).tolist() == [0, 1, 2, 3]
    assert expert_actions("detection", [[0.5, -0.8, -20]], [0.0]).tolist() == [4]
    assert expert_actions("descent", [[0.3, -0.3, -2]], [0.0]).tolist() == [4]
    assert expert_actions("descent", [[0.8, 0.0, -2]], [0.0]).tolist() == [0]
    # From 15 m up the descent tolerates 0.08 m per metre of height: 1.2 m.
    assert expert_actions("descent", [[1.0, 0.0, -15]], [0.0]).tolist() == [4]
    # Landing: descend as in the descent above 1.5 m, land within 0.5 m below it.
    assert expert_actions("landing", [[1.0, 0.0, -15]], [0.0]).tolist() == [5]
    assert expert_actions("landing", [[0.4, 0.2, -1.2]], [0.0]).tolist() == [6]
    assert expert_actions("landing", [[0.7, 0.0, -1.2]], [0.0]).tolist() == [0]
    with pytest.raises(ValueError, match="no expert for task"):
        expert_actions("hover", offset, yaw)


@pytest.mark.parametrize("task", ["detection", "descent", "landing"])
def test_expert_solves_its_task_from_the_true_offsets(task):
    import gymnasium as gym

    from deckland.agents.expert import expert_actions_from_infos
    from deckland.agents.train import TASKS

    envs = gym.make_vec(TASKS[task], num_envs=16, vectorization_mode="vector_entry_point")
    _, infos = envs.reset(seed=3)
    ended = np.zeros(16, bool)
    success = np.zeros(16, bool)
    for _ in range(80):
        _, _, terminated, truncated, infos = envs.step(expert_actions_from_infos(task, infos))
        finished = (terminated | truncated) & ~ended
        success |= finished & infos["success"]
        ended |= finished
        if ended.all():
            break
    # Landing starts up to 15 m off: some runs use up the 80 steps before touching down.
    assert ended.all() and success.mean() >= (0.8 if task == "landing" else 0.9)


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


def test_exported_model_keeps_its_input_norm(tmp_path):
    net = QNetwork(5, input_norm="frame")
    path = export_model(net, TrainConfig(input_norm="frame"), tmp_path / "m.pt")
    loaded = load_network(path, 5)
    assert loaded.input_norm == "frame"
    obs = torch.as_tensor(np.random.default_rng(1).integers(0, 255, (2, 4, 84, 84), np.uint8))
    assert torch.allclose(loaded(obs), net(obs), atol=1e-2)


def _episodes(buffer, n_episodes, length=5, final_reward=lambda e: 1.0):
    """Episodes whose frame (e, t) is filled with 10e + t."""
    for e in range(n_episodes):
        obs = np.stack([np.full((2, 2), 10 * e, np.uint8)] * 4)
        for t in range(1, length + 1):
            frame = np.full((2, 2), 10 * e + t, np.uint8)
            nxt = np.concatenate([obs[1:], frame[None]])
            done = t == length
            buffer.add(obs, 0, final_reward(e) if done else -0.01, nxt, done, t == 1)
            obs = nxt


def _assert_one_episode_per_stack(batch):
    for stack in (batch.obs, batch.next_obs):
        episodes = stack[:, :, 0, 0] // 10
        assert np.all(episodes == episodes[:, :1]), "a stack mixes two episodes"
        steps = stack[:, :, 0, 0] % 10
        assert np.all(np.diff(steps.astype(int), axis=1) >= 0)


def test_partitioned_batches_are_8_8_16():
    replay = PartitionedReplay((50, 50, 200), frame_shape=(2, 2))
    _episodes(replay, 20, final_reward=lambda e: 1.0 if e % 2 else -1.0)
    batch = replay.sample(np.random.default_rng(0), 32)
    assert list(replay.counts(32)) == [8, 8, 16]
    assert np.sum(batch.rewards > 0) == 8 and np.sum(batch.rewards < -0.5) == 8
    assert np.sum(np.isclose(batch.rewards, -0.01)) == 16
    _assert_one_episode_per_stack(batch)
    assert np.all(batch.next_obs[:, :3] == batch.obs[:, 1:])


def test_partitioned_fallback_when_a_partition_is_empty():
    replay = PartitionedReplay((50, 50, 200), frame_shape=(2, 2))
    _episodes(replay, 6, final_reward=lambda e: -1.0)  # no positive reward yet
    counts = replay.counts(32)
    assert counts[0] == 0 and counts.sum() == 32
    # The positive share goes to the others in proportion to their fractions (1 : 2).
    assert list(counts) == [0, 11, 21] or list(counts) == [0, 10, 22]
    batch = replay.sample(np.random.default_rng(1), 32)
    assert len(batch.rewards) == 32 and not np.any(batch.rewards > 0)


def test_ring_overwrite_per_partition_keeps_the_newest():
    replay = PartitionedReplay((3, 3, 200), frame_shape=(2, 2))
    _episodes(replay, 10, final_reward=lambda e: 1.0)
    positive = replay.parts[0]
    assert len(positive) == 3
    batch = positive.sample(np.random.default_rng(0), 64)
    episodes = set((batch.obs[:, -1, 0, 0] // 10).tolist())
    assert episodes == {7, 8, 9}
    _assert_one_episode_per_stack(batch)


def test_uniform_buffer_never_samples_overwritten_frames():
    buffer = ReplayBuffer(12, (2, 2))
    _episodes(buffer, 9)
    batch = buffer.sample(np.random.default_rng(0), 200)
    _assert_one_episode_per_stack(batch)
    assert np.all(batch.next_obs[:, :3] == batch.obs[:, 1:])


def _tiny(task="detection", steps=48, toml=None, **kw):
    """A run small enough for a test; ``toml``: a config file that sets the textures."""
    settings = {
        "task": task,
        "steps": steps,
        "num_envs": 4,
        "prefill": 16,
        "batch_size": 8,
        "update_every": 4,
        "target_sync": 16,
        "eval_every": 10**9,
        "checkpoint_every": 24,
        "replay_capacities": (100, 100, 400),
        "textures": None if toml else "single",
    }
    return config_from("cpu", toml, **{**settings, **kw})


@pytest.mark.parametrize("task", ["detection", "descent", "landing"])
def test_train_save_load_evaluate(tmp_path, task):
    from deckland.agents.models import N_ACTIONS
    from deckland.bench.evaluate import evaluate

    config = _tiny(task)
    state = train(config, tmp_path, progress=False)
    assert state.step >= config.steps and state.updates > 0
    network = load_network(tmp_path / "model.pt", n_actions=N_ACTIONS[task])
    result = evaluate(DQNAgent(network), config.env_id, 2, progress=False, textures="single")
    assert 0.0 <= result["success_rate"] <= 1.0
    assert (tmp_path / "scalars.csv").read_text().startswith("step,name,value")


def test_corrupt_or_mismatched_files_give_clear_errors(tmp_path):
    config = _tiny()
    train(config, tmp_path, progress=False)
    with pytest.raises(ValueError, match="7 actions|trained for another task"):
        load_network(tmp_path / "model.pt", n_actions=7)
    model = tmp_path / "model.pt"
    data = bytearray(model.read_bytes())
    data[len(data) // 2] ^= 0xFF
    (tmp_path / "broken.pt").write_bytes(bytes(data))
    with pytest.raises(ValueError, match="corrupt|checksum"):
        load_network(tmp_path / "broken.pt")
    (tmp_path / "checkpoint.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="corrupt"):
        load_checkpoint(tmp_path, config)
    with pytest.raises(ValueError, match="another config"):
        train(_tiny(lr=1e-3), tmp_path / "other", progress=False)
        load_checkpoint(tmp_path / "other", config)


def _parameters(state):
    networks = [state.learner.online]
    if state.learner.average is not None:
        networks.append(state.learner.average)
    return [p.detach().clone() for net in networks for p in net.parameters()]


def _random_batch(n=8, n_actions=5, seed=0):
    from deckland.agents.replay import Batch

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
    from deckland.agents.dqn import DQNLearner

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


def test_model_is_the_best_evaluated_weights(tmp_path):
    state = train(_tiny(steps=48, eval_every=16, eval_episodes=1), tmp_path, progress=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["model"] == "best.pt" and 0 < summary["best_step"] <= state.step
    assert (tmp_path / "model.pt").read_bytes() == (tmp_path / "best.pt").read_bytes()
    assert (tmp_path / "last.pt").is_file()
    evaluations = [
        line for line in (tmp_path / "scalars.csv").read_text().splitlines() if "eval/" in line
    ]
    assert len(evaluations) == 2  # at steps 32 and 48: none in the pre-fill (16 steps)
    # Without evaluations the last weights are the model.
    train(_tiny(steps=24), tmp_path / "none", progress=False)
    assert (tmp_path / "none/model.pt").read_bytes() == (tmp_path / "none/last.pt").read_bytes()


def test_killed_and_resumed_run_equals_an_unbroken_one(tmp_path):
    full = train(_tiny(steps=48), tmp_path / "full", progress=False)
    train(_tiny(steps=24), tmp_path / "broken", progress=False)  # "killed" at step 24
    resumed = train(_tiny(steps=48), tmp_path / "broken", resume=True, progress=False)
    assert resumed.step == full.step and resumed.updates == full.updates
    for a, b in zip(_parameters(full), _parameters(resumed), strict=True):
        assert torch.equal(a, b)


def test_run_on_a_weighted_texture_list_from_toml_resumes(tmp_path):
    """A TOML list of textures (a hard ground listed twice) trains and resumes: the
    config saved in the checkpoint compares equal to the one read again from TOML."""
    toml = tmp_path / "weighted.toml"
    toml.write_text('textures = ["grass-1", "sand-7", "sand-7"]\n')
    config = _tiny(steps=24, toml=str(toml))
    assert config.textures == ("grass-1", "sand-7", "sand-7")
    train(config, tmp_path / "run", progress=False)
    resumed = train(_tiny(steps=48, toml=str(toml)), tmp_path / "run", resume=True, progress=False)
    assert resumed.step >= 48
    assert json.loads((tmp_path / "run" / "config.json").read_text())["textures"] == [
        "grass-1",
        "sand-7",
        "sand-7",
    ]


def test_same_seed_same_parameters(tmp_path):
    a = train(_tiny(steps=24), tmp_path / "a", progress=False)
    b = train(_tiny(steps=24), tmp_path / "b", progress=False)
    c = train(_tiny(steps=24, seed=1), tmp_path / "c", progress=False)
    assert all(torch.equal(x, y) for x, y in zip(_parameters(a), _parameters(b), strict=True))
    assert not all(torch.equal(x, y) for x, y in zip(_parameters(a), _parameters(c), strict=True))


def test_export_is_fp16_with_checksum(tmp_path):
    from deckland.agents.train import TrainConfig

    path = export_model(QNetwork(5), TrainConfig(), tmp_path / "m.pt")
    payload = torch.load(path, weights_only=False)
    assert len(payload["meta"]["sha256"]) == 64
    import io

    weights = torch.load(io.BytesIO(payload["weights"]), weights_only=True)
    assert all(w.dtype == torch.float16 for w in weights.values())


@pytest.mark.slow
def test_learns_a_trivial_case(tmp_path):
    """From a 2 m start square every trigger succeeds: plain DQN (no expert, no auxiliary
    loss, the thesis's RMSProp) finds that out from random exploration alone."""
    from deckland.agents.dqn import DQNAgent
    from deckland.bench.evaluate import evaluate

    config = config_from(
        "thesis",
        steps=3_000,
        num_envs=8,
        prefill=500,
        epsilon_decay_steps=1_500,
        # γ 0.9: triggering now is worth 1, after one more move 0.89. With the thesis's
        # 0.99 the gap is 0.02 and the greedy choice flips with every few updates
        # (measured here: 0.8 after 3k steps, 0.5 after 6k).
        gamma=0.9,
        target_sync=500,
        eval_every=10**9,
        checkpoint_every=10**9,
        textures="single",
        start_box=2.0,
        replay_capacities=(2000, 2000, 8000),
        torch_threads=2,
    )
    state = train(config, tmp_path, progress=False)
    result = evaluate(
        DQNAgent(state.learner.online),
        config.env_id,
        20,
        progress=False,
        textures="single",
        start_box=2.0,
    )
    assert result["success_rate"] >= 0.9, result


def test_start_box_reaches_the_training_envs():
    from deckland.agents.train import _new_state

    state = _new_state(_tiny(start_box=2.0, num_envs=16))
    # Body-frame offsets of the first observations: within the 2 m square (half-diagonal 1.42).
    assert np.all(np.hypot(*state.pad_offset.T) <= 1.42)
    wide = _new_state(_tiny(num_envs=16))
    assert np.hypot(*wide.pad_offset.T).max() > 1.5


def test_time_outs_bootstrap_unless_configured_terminal():
    from deckland.agents.train import TrainConfig, stored_done

    thesis, finite = TrainConfig(), TrainConfig(terminal_timeouts=True)
    assert stored_done(thesis, True, False) and stored_done(finite, True, False)
    assert not stored_done(thesis, False, True)  # a time-out bootstraps (the thesis)
    assert stored_done(finite, False, True)
    assert not stored_done(finite, False, False)


def test_pretraining_learns_from_the_prefill_before_acting(tmp_path):
    """DQfD pre-training: after the expert pre-fill, `pretrain_updates` updates happen
    before the first greedy step; the replay then holds only the pre-fill."""
    from deckland.agents import train as train_module

    seen = []
    original = train_module._pretrain

    def spy(state, out, log, progress):
        seen.append((state.step, len(state.replay)))
        original(state, out, log, progress)

    train_module._pretrain = spy
    try:
        state = train(_tiny(steps=24, pretrain_updates=5), tmp_path, progress=False)
    finally:
        train_module._pretrain = original
    assert seen == [(16, seen[0][1])] and 0 < seen[0][1] <= 16
    assert state.pretrained == 5 and state.updates == (24 - 16) // 4
    logged = (tmp_path / "scalars.csv").read_text()
    assert "pretrain/eval_success_rate" in logged  # the pre-trained policy is a candidate
    with pytest.raises(ValueError, match="prefill_policy"):
        _tiny(pretrain_updates=5, prefill_policy="random")


def _train_killed_at_update(monkeypatch, config, out, n):
    """Train into ``out`` until the ``n``-th learner update, which is "killed"."""
    from deckland.agents.dqn import DQNLearner

    original, calls = DQNLearner.update, []

    def dies(self, batch):
        calls.append(1)
        if len(calls) == n:
            raise KeyboardInterrupt
        return original(self, batch)

    monkeypatch.setattr(DQNLearner, "update", dies)
    with pytest.raises(KeyboardInterrupt):
        train(config, out, progress=False)
    monkeypatch.setattr(DQNLearner, "update", original)


def test_run_killed_in_pretraining_resumes_exactly(tmp_path, monkeypatch):

    config = _tiny(steps=24, pretrain_updates=6, checkpoint_every=8)  # a checkpoint / 2
    full = train(config, tmp_path / "full", progress=False)
    _train_killed_at_update(monkeypatch, config, tmp_path / "broken", 5)
    resumed = train(config, tmp_path / "broken", resume=True, progress=False)
    assert resumed.pretrained == full.pretrained == 6
    for a, b in zip(_parameters(full), _parameters(resumed), strict=True):
        assert torch.equal(a, b)


def test_killed_run_resumes_its_log_without_the_rows_after_the_checkpoint(tmp_path, monkeypatch):
    """A run killed after its checkpoint wrote evaluations the resumed run writes again:
    the log keeps each once, as an unbroken run's; a fresh run starts the log anew."""

    config = _tiny(steps=48, eval_every=8, eval_episodes=1, checkpoint_every=24)

    def evaluations(folder):
        lines = (folder / "scalars.csv").read_text().splitlines()
        return [line for line in lines if line.split(",")[1].startswith("eval/")]

    train(config, tmp_path / "full", progress=False)
    # Killed at the update due at step 44: the evaluations at 32 and 40 are written.
    _train_killed_at_update(monkeypatch, config, tmp_path / "broken", 7)
    assert len(evaluations(tmp_path / "broken")) == 3  # steps 24, 32, 40
    train(config, tmp_path / "broken", resume=True, progress=False)
    assert evaluations(tmp_path / "broken") == evaluations(tmp_path / "full")
    assert [line.split(",")[0] for line in evaluations(tmp_path / "full")] == [
        "24",
        "32",
        "40",
        "48",
    ]
    train(config, tmp_path / "full", progress=False)  # again from scratch, same folder
    assert len(evaluations(tmp_path / "full")) == 4


def test_final_margin_holds_back_a_trigger_the_net_is_not_sure_of():
    """With final_margin the last action (the trigger) needs a Q-value lead of at least the
    margin over the best other action; without it the agent is plainly greedy."""
    net = QNetwork(5)
    last = net.head[-1]
    with torch.no_grad():
        last.weight.zero_()
        last.bias.copy_(torch.tensor([0.5, 0.1, 0.0, 0.0, 0.7]))  # trigger leads by 0.2
    obs = np.zeros((4, 84, 84), np.uint8)
    assert DQNAgent(net).act(obs) == 4
    assert DQNAgent(net, final_margin=0.1).act(obs) == 4
    assert DQNAgent(net, final_margin=0.3).act(obs) == 0  # the best move instead
    with pytest.raises(ValueError, match="final_margin"):
        DQNAgent(net, final_margin=-1.0)


def test_move_directions_point_where_the_camera_sees_the_pad():
    """MOVE_DIRECTIONS (the image direction of each move, which the symmetry averaging
    relies on) agrees with the camera: the expert's move towards the pad, from the true
    offset, points from the frame's centre towards the pad's pixel."""
    import gymnasium as gym

    from deckland.agents.expert import expert_actions

    env = gym.make("deckland/LandmarkDetection-v0")
    checked = 0
    for seed in range(40):
        _, info = env.reset(seed=seed)
        action = int(expert_actions("detection", info["offset"], info["uav_yaw"])[0])
        column, row = np.asarray(info["pad_pixel"], float).reshape(2) - 41.5
        if action == 4 or not np.isfinite(row) or max(abs(row), abs(column)) < 3:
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
        moves = [d_row * row + d_column * column for d_row, d_column in MOVE_DIRECTIONS]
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
    assert DQNAgent(net, symmetry="dihedral").act(obs[0]) == 0  # forward: 31 px vs 20 px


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
    assert DQNAgent(net).act(obs[0].numpy()) == 0
    assert DQNAgent(net, symmetry="rotations").act(obs[0].numpy()) == 4
    with pytest.raises(ValueError, match="unknown symmetry"):
        DQNAgent(net, symmetry="mirror")
