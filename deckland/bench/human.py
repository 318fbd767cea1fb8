"""``deckland play``: a person flies a benchmark test from the keyboard.

The pilot sees what the networks see — the newest 84 × 84 bottom-camera frame, enlarged
— once per macro-step (the task's frame rate), under the task's step limit, on the same
cases (seeds) as the agents of ``deckland bench``. Keys: ``w`` forward, ``s`` backward,
``a`` left, ``d`` right, space (or ``t`` / ``x``) triggers (detection) or descends
(descent), ``q`` quits. The image is drawn in the terminal with ANSI colours (two
pixel rows per character row), or in a matplotlib window with ``--window``. Each
session is saved as JSON in the evaluation's format, so ``deckland bench --agents
...,human --human DIR`` adds a ``human`` row.
"""

from __future__ import annotations

import json
import sys
import time
from collections import defaultdict
from collections.abc import Iterator
from pathlib import Path

import gymnasium as gym
import numpy as np

from deckland import files
from deckland.bench.suites import SEED, SUITES
from deckland.envs.tasks import DetectionAction as Key
from deckland.evaluation import summarise

KEYS = {
    "w": Key.FORWARD,
    "s": Key.BACKWARD,
    "a": Key.LEFT,
    "d": Key.RIGHT,
    " ": Key.TRIGGER,
    "t": Key.TRIGGER,
    "x": Key.TRIGGER,
}
"""Key → action; the last one triggers (detection) or descends (descent), the same index."""
QUIT = "q"


def terminal_image(frame: np.ndarray, scale: int = 1) -> str:
    """A grey frame as ANSI true-colour text: '▀' with the upper pixel as foreground and
    the lower as background, so a character row shows two pixel rows."""
    if scale > 1:
        frame = np.repeat(np.repeat(frame, scale, axis=0), scale, axis=1)
    if frame.shape[0] % 2:
        frame = np.vstack([frame, frame[-1:]])
    rows = []
    for top, bottom in zip(frame[0::2], frame[1::2], strict=True):
        rows.append(
            "".join(
                f"\x1b[38;2;{a};{a};{a}m\x1b[48;2;{b};{b};{b}m▀"
                for a, b in zip(top.tolist(), bottom.tolist(), strict=True)
            )
            + "\x1b[0m"
        )
    return "\n".join(rows)


def _keys_from_terminal() -> Iterator[str]:
    """Single key presses from a terminal (raw mode), or lines from a pipe."""
    if not sys.stdin.isatty():
        for line in sys.stdin:
            yield from line.rstrip("\n") or " "
        return
    import termios
    import tty

    fd = sys.stdin.fileno()
    old = termios.tcgetattr(fd)
    try:
        tty.setcbreak(fd)
        while True:
            yield sys.stdin.read(1)
    finally:
        termios.tcsetattr(fd, termios.TCSADRAIN, old)


class _Window:
    """A matplotlib window that shows the frame and collects key presses."""

    def __init__(self) -> None:
        import matplotlib.pyplot as plt

        self.plt = plt
        self.fig, self.ax = plt.subplots(figsize=(5, 5))
        self.pressed: list[str] = []
        self.fig.canvas.mpl_connect("key_press_event", lambda e: self.pressed.append(e.key))
        self.image = None

    def show(self, frame: np.ndarray, text: str) -> None:
        if self.image is None:
            self.image = self.ax.imshow(frame, cmap="gray", vmin=0, vmax=255)
            self.ax.axis("off")
        else:
            self.image.set_data(frame)
        self.ax.set_title(text, fontsize=9)
        self.fig.canvas.draw_idle()

    def keys(self) -> Iterator[str]:
        while self.plt.fignum_exists(self.fig.number):
            self.plt.pause(0.05)
            while self.pressed:
                key = self.pressed.pop(0)
                yield " " if key == "space" else key


def play(
    suite: str = "detection",
    test: str = "uniform textures",
    episodes: int = 5,
    out: str | Path = "results/human",
    keys: Iterator[str] | str | None = None,
    window: bool = False,
    show: bool = True,
    stream=None,
) -> Path:
    """Fly ``episodes`` episodes of a benchmark test; returns the saved session file."""
    if suite not in SUITES or suite == "landing":
        valid = ", ".join(s for s in SUITES if s != "landing")
        raise ValueError(f"a person plays the detection or descent suites ({valid}), not {suite!r}")
    tests = {t.name: t for t in SUITES[suite]}
    if test not in tests:
        raise ValueError(f"unknown test {test!r} of suite {suite}; valid: {', '.join(tests)}")
    spec = tests[test]
    stream = stream or sys.stdout
    viewer = _Window() if window else None
    if isinstance(keys, str):
        keys = iter(keys)
    elif keys is None:
        keys = viewer.keys() if viewer else _keys_from_terminal()
    env = gym.make(spec.env_id, **spec.kwargs)
    final = "trigger" if spec.task == "detection" else "descend"
    records = []
    quit_ = False
    for k in range(episodes):
        obs, info = env.reset(seed=SEED + k)
        steps, started = 0, time.perf_counter()
        while True:
            text = (
                f"{suite} / {test} — episode {k + 1}/{episodes}, step {steps}"
                f" — w/s/a/d move, space {final}, q quit"
            )
            if viewer:
                viewer.show(obs[-1], text)
            elif show:
                stream.write("\x1b[H\x1b[2J" + terminal_image(obs[-1]) + "\n" + text + "\n")
                stream.flush()
            action = None
            for key in keys:
                if key == QUIT:
                    quit_ = True
                    break
                if key in KEYS:
                    action = KEYS[key]
                    break
            if quit_ or action is None:
                quit_ = True
                break
            obs, _, terminated, truncated, info = env.step(action)
            steps += 1
            if terminated or truncated:
                records.append(
                    {
                        "seed": SEED + k,
                        "texture": info["texture"],
                        "success": bool(info["success"]),
                        "steps": steps,
                        "off_target": bool(terminated and not info["success"]),
                        "seconds": time.perf_counter() - started,
                    }
                )
                break
        if quit_:
            break
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"session-{suite}-{test.replace(' ', '_')}-{time.strftime('%Y%m%d-%H%M%S')}.json"
    files.write_text(
        path,
        json.dumps(
            {
                "agent": "human",
                "suite": suite,
                "test": test,
                "env": spec.env_id,
                "env_kwargs": spec.kwargs,
                "episodes": records,
            },
            indent=2,
        ),
    )
    successes = sum(r["success"] for r in records)
    stream.write(f"{successes}/{len(records)} successful; session saved to {path}\n")
    return path


def load_sessions(folder: str | Path) -> list[dict]:
    """All sessions in ``folder`` merged per (suite, test) into evaluation-format results."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"human sessions folder {str(folder)!r} does not exist")
    merged = defaultdict(list)
    meta = {}
    for path in sorted(folder.glob("session-*.json")):
        try:
            session = json.loads(path.read_text())
            key = (session["suite"], session["test"])
            merged[key] += session["episodes"]
        except (json.JSONDecodeError, KeyError) as error:
            raise ValueError(f"{str(path)!r} is not a deckland play session ({error})") from error
        meta[key] = session
    results = []
    for (suite, test), episodes in merged.items():
        if not episodes:
            continue
        session = meta[(suite, test)]
        summary = summarise(episodes, session["env"], session["env_kwargs"])
        results.append({"agent": "human", "suite": suite, "test": test, **summary})
    return results
