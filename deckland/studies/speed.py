"""``deckland bench-speed``: macro-steps per second single and batched, frames per second.

Figures are measured side by side in one run and compared as ratios with QLaB, whose
Gazebo simulation ran at about 5× real time with 2 s actions: about 2.5 macro-steps/s.
"""

from __future__ import annotations

import itertools
import resource
import time

import cv2
import gymnasium as gym
import numpy as np

from deckland import checks, hardware
from deckland.envs.tasks import TASKS

QLAB_MACRO_STEPS_PER_SECOND = 2.5


def _peak_rss_mb() -> float:
    """Peak resident memory of this process so far (an upper bound for what we measure)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _prepare_textures(core) -> None:
    """Generate the task's textures before timing: generation is a one-off cost per process."""
    from deckland.sim.texture_sets import get_texture

    for name in core.texture_list:
        texture = get_texture(name)
        for level in range(len(texture.pyramid(True))):
            texture.tiled_level(True, level)


def _single(env_id: str, steps: int, seed: int) -> float:
    """Macro-steps per second of one env, as an agent steps it."""
    env = gym.make(env_id, textures="test")
    _prepare_textures(env.unwrapped.core)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    n_actions = env.action_space.n
    # Warm-up: first-touch texture generation and JIT are not what we measure.
    for _ in range(5):
        env.step(int(rng.integers(n_actions - 1)))
    env.reset(seed=seed)
    done_steps = 0
    start = time.perf_counter()
    while done_steps < steps:
        # Moves only, so episodes last to their limit; resets are included in the time.
        _, _, terminated, truncated, _ = env.step(int(rng.integers(n_actions - 1)))
        done_steps += 1
        if terminated or truncated:
            env.reset()
    return done_steps / (time.perf_counter() - start)


def _batched(env_id: str, num_envs: int, steps: int, seed: int) -> tuple[float, float]:
    """Macro-steps per second of the native vector env, and its memory."""
    envs = gym.make_vec(
        env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", textures="test"
    )
    _prepare_textures(envs.unwrapped.core)
    envs.reset(seed=seed)
    rng = np.random.default_rng(seed)
    n_actions = envs.single_action_space.n
    envs.step(rng.integers(0, n_actions - 1, num_envs))
    start = time.perf_counter()
    for _ in range(steps):
        envs.step(rng.integers(0, n_actions - 1, num_envs))
    rate = steps * num_envs / (time.perf_counter() - start)
    return rate, _peak_rss_mb()


def _frames(camera: str, frames: int, mip_filter: str | None = None) -> float:
    """Frames per second of one camera's renderer alone."""
    from dataclasses import replace

    from deckland.sim.camera import CAMERA_PROFILES
    from deckland.sim.world import World, WorldConfig

    bottom = CAMERA_PROFILES["qlab"]["bottom"]
    if mip_filter:
        bottom = replace(bottom, mip_filter=mip_filter)
    world = World(
        1,
        WorldConfig(
            platform="usv-roll-pitch" if camera == "front" else "static", bottom_camera=bottom
        ),
    )
    world.reset(
        np.array([0]),
        np.random.default_rng(0),
        np.array([[-4.0, 0.0, 1.6] if camera == "front" else [1.0, 0.5, 12.0]]),
        np.array([0.0]),
        ["water-11" if camera == "front" else "grass-11"],
        [None],
    )
    world.image(0, camera)
    start = time.perf_counter()
    for k in range(frames):
        world.time[0] = 0.01 * k
        world.image(0, camera)
    return frames / (time.perf_counter() - start)


def bench_speed(
    env_id: str = TASKS["detection"].env_id,
    steps: int = 2000,
    num_envs: int = 64,
    batch_steps: int = 60,
    frames: int = 2000,
    threads: int = 1,
    seed: int = 0,
) -> dict:
    """Measure and return the figures (also printed by the CLI)."""

    cv2.setNumThreads(threads)
    single = _single(env_id, steps, seed)
    batched, memory = _batched(env_id, num_envs, batch_steps, seed)
    bottom = _frames("bottom", frames)
    bottom_trilinear = _frames("bottom", frames, "trilinear")
    front = _frames("front", max(20, frames // 100))
    return {
        "env": env_id,
        "threads": threads,
        "physics_hz": 100,
        "single_macro_steps_per_s": single,
        "batched_macro_steps_per_s": batched,
        "num_envs": num_envs,
        "batched_memory_mb": memory,
        "bottom_frames_per_s": bottom,
        "bottom_trilinear_frames_per_s": bottom_trilinear,
        "front_frames_per_s": front,
        "qlab_macro_steps_per_s": QLAB_MACRO_STEPS_PER_SECOND,
    }


def format_speed(r: dict) -> str:
    """The speed figures as a table beside QLaB's."""
    q = r["qlab_macro_steps_per_s"]
    rows = [
        (
            "one env, macro-steps/s",
            r["single_macro_steps_per_s"],
            f"{r['single_macro_steps_per_s'] / q:,.0f}×",
        ),
        (
            f"{r['num_envs']} batched envs, macro-steps/s",
            r["batched_macro_steps_per_s"],
            f"{r['batched_macro_steps_per_s'] / q:,.0f}×",
        ),
        ("bottom camera 84×84, frames/s", r["bottom_frames_per_s"], ""),
        ("  same, trilinear mip filter, frames/s", r["bottom_trilinear_frames_per_s"], ""),
        ("front camera 640×360 colour, frames/s", r["front_frames_per_s"], ""),
        (f"peak memory of the process with {r['num_envs']} envs, MB", r["batched_memory_mb"], ""),
    ]
    lines = [
        f"deckland bench-speed — {r['env']}, physics {r['physics_hz']} Hz, "
        f"{r['threads']} OpenCV thread(s)",
        f"{'measure':42s} {'deckland':>12s} {'vs QLaB (2.5/s)':>16s}",
    ]
    lines += [f"{name:42s} {value:12,.1f} {ratio:>16s}" for name, value, ratio in rows]
    return "\n".join(lines)


def bench_updates(
    batch_sizes=(32, 64, 128),
    threads: int = 2,
    repeats: int = 7,
    warmup: int = 2,
    layouts=("qlab", "nature"),
) -> list[dict]:
    """Training updates of the Q-network (double DQN + the cpu preset's auxiliary losses)
    per batch size and layout: fp32, fp32 channels-last and, where the CPU has AMX, bf16
    autocast channels-last. Each variant gets ``warmup`` untimed updates, then ``repeats``
    timed one by one (at least 5): the median and the fastest are reported, measured side
    by side in one process so that they compare as ratios (``speedup``: over the first
    layout's fp32 at the same batch size)."""
    import torch

    from deckland.agents.dqn import DQNLearner
    from deckland.agents.replay import Batch

    repeats = checks.integer("repeats", repeats, 5)
    torch.set_num_threads(threads)
    rng = np.random.default_rng(0)
    rows = []
    variants = [("fp32", False, False), ("fp32 channels-last", False, True)]
    if hardware.has_amx():  # elsewhere bf16 is emulated and slower: the learner uses fp32
        variants.append(("bf16 autocast channels-last", True, True))
    for batch_size in batch_sizes:
        stacks = rng.integers(0, 255, (batch_size, 4, 84, 84), dtype=np.uint8)
        batch = Batch(
            stacks,
            rng.integers(0, 5, batch_size),
            rng.choice([-0.01, 1.0, -1.0], batch_size).astype(np.float32),
            stacks,
            rng.random(batch_size) < 0.1,
            rng.integers(0, 5, batch_size),
            rng.integers(
                0, 7 * 7, batch_size
            ),  # a pad cell of every layout's grid (7 × 7 at least)
            rng.normal(size=(batch_size, 2)).astype(np.float32),
        )
        baseline = None
        for layout, (name, use_bf16, channels_last) in itertools.product(layouts, variants):
            learner = DQNLearner(
                5,
                layout=layout,
                bf16=use_bf16,
                expert_weight=1.0,
                pad_weight=1.0,
                offset_weight=1.0,
                optimizer="adam",
            )
            if channels_last:
                for net in (learner.online, learner.target):
                    net.to(memory_format=torch.channels_last)
            for _ in range(warmup):
                learner.update(batch)
            seconds = []
            for _ in range(repeats):
                start = time.perf_counter()
                learner.update(batch)
                seconds.append(time.perf_counter() - start)
            median = float(np.median(seconds))
            baseline = baseline or median
            rows.append(
                {
                    "batch": batch_size,
                    "layout": layout,
                    "variant": name,
                    "ms_median": 1000 * median,
                    "ms_min": 1000 * min(seconds),
                    "samples_per_s": batch_size / median,
                    "speedup": baseline / median,
                    "repeats": repeats,
                }
            )
    return rows


def format_updates(rows: list[dict]) -> str:
    """The DQN update cost as a table: median and fastest of the repeats, and the median's
    speed-up over fp32 at the same batch size."""
    note = "" if hardware.has_amx() else " (no AMX: bf16 not measured, training uses fp32)"
    lines = [
        f"updates: median and fastest of {rows[0]['repeats'] if rows else 0} after a warm-up{note}",
        f"{'batch':>5s}  {'layout':7s} {'variant':28s} {'median ms':>10s} {'min ms':>8s}"
        f" {'samples/s':>10s} {'vs qlab fp32':>13s}",
    ]
    lines += [
        f"{r['batch']:5d}  {r['layout']:7s} {r['variant']:28s} {r['ms_median']:10.0f}"
        f" {r['ms_min']:8.0f} {r['samples_per_s']:10.0f} {r['speedup']:12.2f}×"
        for r in rows
    ]
    return "\n".join(lines)
