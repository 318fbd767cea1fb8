"""The heave-timed touchdown against landing at once, in two measures.

* The touchdown alone (:func:`touchdown_trials`): the hierarchy put centred 2.4 m over a
  heaving deck after 20 s of hovering over it (as after a descent through the range
  finder's reach), then left to land; the variants of the timing it was chosen among,
  on the validation split's grounds and seeds.
* The full landing (:func:`heave_timing`): the shipped marine hierarchy, the one that
  flies at sea, on the sea suite's full landings in calm air, with its heave timer
  (``hierarchy-marine-timed``) and without it (``hierarchy-marine``), on the same
  episodes.
"""

from __future__ import annotations

import numpy as np

from deckland.agents.hierarchy import FOLLOWING_HOLD_SECONDS
from deckland.bench.suites import SEA_RANGE_HZ, SPLITS, sea_landing_tests
from deckland.envs.detection import MOVE_SECONDS

VARIANTS = ("at once", "heave-timed")
STATES = (2, 3, 4, 5)
TOUCHDOWN_CHOICES = {
    "at once": None,
    "timed, no step down": {"step_down": False},
    "timed, step down": {"crest_clearance": 0.0},
    "timed, step down clear of 2.5 sd": {"crest_clearance": 2.5},
    "timed, step down clear of 2 sd": {"crest_clearance": 2.0},
}
"""The touchdown timings compared on validation (hierarchy arguments; None: no timer).
The ``-timed`` hierarchies have the last, the one that landed most (docs: benchmark)."""
TOUCHDOWN_HEIGHT = 2.4
"""m over the pad where a touchdown trial starts, under the hierarchy's 2.5 m."""


class _Descending:
    """The sub-policies of a touchdown trial: centred over the pad, the hierarchy asks them
    only when the pad is out of view, and they then say descend (hold and look again)."""

    def reset(self) -> None:
        pass

    def act(self, observation) -> int:
        from deckland.agents.hierarchy import SUB_DESCEND

        return SUB_DESCEND


def touchdown_trial(seed: int, settings: dict | None, **env_kwargs) -> dict:
    """One touchdown of the hierarchy from :data:`TOUCHDOWN_HEIGHT` over the pad:
    ``settings`` are its timing arguments (None: land at once). Returns the impact speed
    (NaN when it never touched down), the clock at the end, the waits, the success, and
    whether the deck rose into the drone while it hovered (``struck_hovering``: the trial
    then ends there, before its touchdown)."""
    import gymnasium as gym

    from deckland.agents.heave import HeaveTimer
    from deckland.agents.hierarchy import HierarchicalLandingAgent
    from deckland.envs.base import SensorReadings
    from deckland.envs.tasks import LandingAction

    env = gym.make("deckland/Landing-v0", **{"range_hz": SEA_RANGE_HZ, **env_kwargs})
    _, info = env.reset(seed=seed)
    start = info["pad_position"] + np.array([0.0, 0.0, TOUCHDOWN_HEIGHT])
    observation, info = env.reset(seed=seed, options={"uav_position": start})
    timer = None if settings is None else HeaveTimer()
    agent = HierarchicalLandingAgent(_Descending(), _Descending(), heave=timer, **(settings or {}))
    agent.observe(SensorReadings(info))
    terminated = truncated = False
    for _ in range(5):  # 20 s over the deck, as in a descent through the finder's reach
        observation, _, terminated, truncated, info = env.step(LandingAction.STOP)
        agent.observe(SensorReadings(info))
        if terminated or truncated:
            break
    struck_hovering = terminated
    agent.enter_touchdown()
    while not (terminated or truncated):
        observation, _, terminated, truncated, info = env.step(agent.act(observation))
        agent.observe(SensorReadings(info))
    return {
        "impact_speed": info.get("impact_speed", np.nan),
        "time": float(env.unwrapped.core.world.time[0]),
        "waits": agent.waits,
        "success": bool(info["success"]),
        "on_pad": bool(info.get("touchdown_on_pad", False)),
        "struck_hovering": bool(struck_hovering),
    }


def touchdown_trials(
    split: str = "validation", episodes: int = 40, states=(3, 4, 5), progress=True
) -> list[dict]:
    """Each of :data:`TOUCHDOWN_CHOICES` in ``episodes`` touchdowns per sea state, in the
    sea tests' calm-air world (the camera tier, drag and ground effect)."""
    from tqdm import tqdm

    rows = []
    jobs = [(state, name) for state in states for name in TOUCHDOWN_CHOICES]
    for state, name in tqdm(jobs, desc="touchdown trials", unit="job", disable=not progress):
        test = _calm_landing_tests(split, (state,))[0]
        trials = [
            touchdown_trial(SPLITS[split] + k, TOUCHDOWN_CHOICES[name], **test.kwargs)
            for k in range(episodes)
        ]
        rows.append(
            {
                "test": test.name,
                "variant": name,
                **_counts(trials),
                "mean_waits": _mean([t["waits"] for t in trials if not t["struck_hovering"]]),
            }
        )
    return rows


def _counts(trials: list[dict]) -> dict:
    """The episodes, how many the deck struck while the drone hovered before its
    touchdown, and of the rest (the touchdowns the variant flew): landings, touchdowns,
    those over 1 m/s or off the pad, and the mean impact speed (NaN: none)."""
    flown = [t for t in trials if not t["struck_hovering"]]
    impact = np.array([t["impact_speed"] for t in flown], np.float64)
    touched = np.isfinite(impact)
    on_pad = np.array([t["on_pad"] for t in flown], bool)
    return {
        "episodes": len(trials),
        "struck_hovering": len(trials) - len(flown),
        "landed": sum(t["success"] for t in flown),
        "touchdowns": int(np.sum(touched)),
        "over_limit": int(np.sum(impact[touched] > 1.0)),
        "off_pad": int(np.sum(touched & ~on_pad)),
        "mean_impact_speed": _mean(impact[touched]),
    }


def _mean(values) -> float:
    """The mean, NaN of none (a row whose every trial was struck)."""
    return float(np.mean(values)) if len(values) else float("nan")


def _shown(value: float) -> str:
    """A table's mean: two decimals, or – where there was none to take."""
    return "–" if np.isnan(value) else f"{value:.2f}"


STRUCK_NOTE = (
    "*Struck hovering*: the deck rose into the drone in those 20 s, before its touchdown"
    " began; the other columns count the rest."
)


def touchdown_markdown(rows: list[dict]) -> str:
    lines = [
        f"The touchdown alone, validation split ({rows[0]['episodes']} touchdowns per row):"
        f" the hierarchy centred {TOUCHDOWN_HEIGHT} m over the pad after 20 s over the deck,"
        f" in each timing it was chosen among. {STRUCK_NOTE}",
        "",
        "| test | touchdown | struck hovering | landed | touchdowns | over 1 m/s"
        " | mean impact (m/s) | mean waits |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        lines.append(
            f"| {row['test']} | {row['variant']} | {row['struck_hovering']} | {row['landed']}"
            f" | {row['touchdowns']} | {row['over_limit']}"
            f" | {_shown(row['mean_impact_speed'])} | {_shown(row['mean_waits'])} |"
        )
    return "\n".join(lines) + "\n"


def _calm_landing_tests(split: str, states) -> list:
    return sea_landing_tests(split, states, winds=(0.0,))


def heave_timing(
    split: str = "validation", episodes: int | None = None, states=STATES, progress=True
) -> list[dict]:
    """One row per sea state and variant: success, touchdowns, too hard, impact speeds
    and the mean episode length in steps."""
    from deckland.agents.hierarchy import shipped_hierarchy
    from deckland.evaluation import evaluate

    rows = []
    for test in _calm_landing_tests(split, states):
        for variant in VARIANTS:
            agent = shipped_hierarchy("marine", heave_timed=variant == "heave-timed")
            result = evaluate(
                agent,
                test.env_id,
                episodes or test.episodes,
                seed=SPLITS[split],
                progress=progress,
                **test.kwargs,
            )
            rows.append({"test": test.name, "variant": variant, **result})
    return rows


def heave_timing_markdown(rows: list[dict], split: str) -> str:
    lines = [
        f"Full landings at sea in calm air, {split} split ({rows[0]['episodes']} episodes per"
        " row, 95 % Wilson intervals), the shipped marine hierarchy landing as soon as it is"
        " centred and with its heave-timed touchdown:",
        "",
        "| test | touchdown | success [95 %] | touchdowns | too hard or steep | off the pad"
        " | mean / highest impact (m/s) |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        low, high = row["success_ci95"]
        mean, top = row.get("mean_impact_speed"), row.get("max_impact_speed")
        impact = "–" if mean is None else f"{mean:.2f} / {top:.2f}"
        lines.append(
            f"| {row['test']} | {row['variant']} | {row['success_rate']:.2f}"
            f" [{low:.2f}–{high:.2f}] | {row['touchdowns']} | {row['too_hard_or_steep']}"
            f" | {row['off_pad']} | {impact} |"
        )
    return "\n".join(lines) + "\n"


FOLLOWING_CHOICES = {
    "2-s steps, full descent": (MOVE_SECONDS, False),
    "0.5-s steps, full descent": (FOLLOWING_HOLD_SECONDS, False),
    "0.5-s steps, following the deck": (FOLLOWING_HOLD_SECONDS, True),
}
"""The continuous landing's last descent: its step (hold, s) and whether it follows the
deck (as ``hierarchy-marine-following``'s follower does); the first is
``hierarchy-marine-continuous``'s, the last ``hierarchy-marine-following``'s."""
HOVER_SECONDS = 20.0
"""s over the deck before a trial's touchdown, as after a descent through the range
finder's reach (the heave fit needs them)."""


def following_trial(seed: int, hold: float, follow: bool, **env_kwargs) -> dict:
    """One last descent on the continuous landing from :data:`TOUCHDOWN_HEIGHT` over the
    pad, after :data:`HOVER_SECONDS` of hovering: on steps of ``hold`` seconds, following
    the deck or at the full rate. Returns the impact speed (NaN: no touchdown in the
    episode), whether it landed and came down on the pad, whether the deck rose into the
    drone while it hovered (``struck_hovering``: the trial then ends there), and its trace:
    the range finder's readings (s, m over what it sees) and the pad's height then (m)."""
    import gymnasium as gym

    from deckland.agents.hierarchy import (
        HierarchicalLandingAgent,
        SetPointHierarchy,
        following_deck_follower,
    )
    from deckland.envs.base import SensorReadings

    hierarchy = HierarchicalLandingAgent(_Descending(), _Descending())
    follower = following_deck_follower() if follow else None
    agent = SetPointHierarchy(hierarchy, hold_seconds=hold, follower=follower)
    kwargs = {"range_hz": SEA_RANGE_HZ, **env_kwargs, **agent.control}
    env = gym.make("deckland/LandingContinuous-v0", **kwargs)
    _, info = env.reset(seed=seed)
    start = info["pad_position"] + np.array([0.0, 0.0, TOUCHDOWN_HEIGHT])
    observation, info = env.reset(seed=seed, options={"uav_position": start})
    agent.reset()
    agent.observe(SensorReadings(info))
    readings: dict[float, float] = {}

    def step(action) -> tuple:
        observation, _, terminated, truncated, info = env.step(action)
        agent.observe(SensorReadings(info))
        # The history holds the step's 10-Hz readings, not only the one at its end.
        readings.update((t, r) for t, r, _ in info["range_history"] if np.isfinite(t))
        return observation, terminated, truncated, info

    step_seconds = agent.control["hold_seconds"] + agent.control["settle_seconds"]
    terminated = truncated = False
    for _ in range(round(HOVER_SECONDS / step_seconds)):
        observation, terminated, truncated, info = step(np.zeros(4, np.float32))
        if terminated or truncated:
            break
    struck_hovering = terminated
    agent.enter_final_descent()
    while not (terminated or truncated):
        observation, terminated, truncated, info = step(agent.act(observation))
    times = np.array(sorted(readings))
    platform = env.unwrapped.core.world.platform
    deck = platform.pose(times, np.zeros(len(times), np.int64))[0][:, 2]
    deck += info["pad_position"][2] - platform.pose(times[-1:], np.zeros(1, np.int64))[0][0, 2]
    return {
        "impact_speed": float(info.get("impact_speed", np.nan)),
        "success": bool(info["success"]),
        "on_pad": bool(info.get("touchdown_on_pad", False)),
        "struck_hovering": bool(struck_hovering),
        "trace": np.column_stack([times, [readings[t] for t in times], deck]),
    }


def following_trials(
    split: str = "validation", episodes: int = 30, states=(3, 4, 5), winds=(0.0, 6.0),
    progress=True,
) -> list[dict]:  # fmt: skip
    """Each of :data:`FOLLOWING_CHOICES` in ``episodes`` last descents per sea state and
    wind, in the sea tests' world; each row keeps the first episode's trace."""
    from tqdm import tqdm

    rows = []
    tests = sea_landing_tests(split, states, winds)
    jobs = [(test, name) for test in tests for name in FOLLOWING_CHOICES]
    for test, name in tqdm(jobs, desc="last descents", unit="job", disable=not progress):
        hold, follow = FOLLOWING_CHOICES[name]
        trials = [
            following_trial(SPLITS[split] + k, hold, follow, **test.kwargs) for k in range(episodes)
        ]
        rows.append(
            {
                "test": test.name,
                "variant": name,
                **_counts(trials),
                "trace": trials[0]["trace"],
                "trace_impact_speed": trials[0]["impact_speed"],
            }
        )
    return rows


def following_markdown(rows: list[dict], split: str) -> str:
    lines = [
        f"The last descent alone on the continuous landing, {split} split"
        f" ({rows[0]['episodes']} per row): {TOUCHDOWN_HEIGHT} m over the pad after"
        f" {HOVER_SECONDS:g} s over the deck, at the full rate on the long and the short"
        " step, and following the deck on the short step (`hierarchy-marine-following`'s)."
        f" {STRUCK_NOTE}",
        "",
        "| test | last descent | struck hovering | landed | over 1 m/s | off the pad"
        " | mean impact (m/s) |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        lines.append(
            f"| {row['test']} | {row['variant']} | {row['struck_hovering']} | {row['landed']}"
            f" | {row['over_limit']} | {row['off_pad']} | {_shown(row['mean_impact_speed'])} |"
        )
    return "\n".join(lines) + "\n"


def plot_following(rows: list[dict], test: str, path) -> None:
    """The first episode of ``test`` in each last descent: the pad's height and the range
    finder's (the pad's plus its reading, the finder some 0.3 m above the feet) against
    time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    chosen = [r for r in rows if r["test"] == test]
    figure, axes = plt.subplots(1, len(chosen), figsize=(4.2 * len(chosen), 3.2), sharey=True)
    for axis, row in zip(np.atleast_1d(axes), chosen, strict=True):
        t, reading, pad = row["trace"].T
        axis.plot(t, pad, color="tab:blue", label="deck (pad)")
        axis.plot(t, pad + reading, color="tab:orange", label="range finder (pad + reading)")
        axis.axvline(HOVER_SECONDS, color="grey", lw=0.8, ls=":")
        impact = row["trace_impact_speed"]
        axis.set_title(f"{row['variant']}\nimpact {impact:.2f} m/s", fontsize=9)
        axis.set_xlabel("s")
        axis.set_xlim(HOVER_SECONDS - 6, t[-1] + 1)
    np.atleast_1d(axes)[0].set_ylabel("height, m")
    np.atleast_1d(axes)[0].legend(fontsize=8, loc="upper right")
    figure.suptitle(f"{test}: the last descent from {TOUCHDOWN_HEIGHT} m", fontsize=10)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
