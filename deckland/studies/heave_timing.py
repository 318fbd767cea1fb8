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

from deckland.bench.suites import SEA_RANGE_HZ, SPLITS, sea_landing_tests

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
    (NaN when it never touched down), the clock at the end, the waits and the success."""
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
    for _ in range(5):  # 20 s over the deck, as in a descent through the finder's reach
        observation, *_, info = env.step(LandingAction.STOP)
        agent.observe(SensorReadings(info))
    agent.enter_touchdown()
    terminated = truncated = False
    while not (terminated or truncated):
        observation, _, terminated, truncated, info = env.step(agent.act(observation))
        agent.observe(SensorReadings(info))
    return {
        "impact_speed": info.get("impact_speed", np.nan),
        "time": float(env.unwrapped.core.world.time[0]),
        "waits": agent.waits,
        "success": bool(info["success"]),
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
        impact = np.array([t["impact_speed"] for t in trials])
        rows.append(
            {
                "test": test.name,
                "variant": name,
                "episodes": episodes,
                "landed": sum(t["success"] for t in trials),
                "over_limit": int(np.sum(impact > 1.0)),
                "touchdowns": int(np.sum(np.isfinite(impact))),
                "mean_impact_speed": float(np.nanmean(impact)),
                "mean_waits": float(np.mean([t["waits"] for t in trials])),
            }
        )
    return rows


def touchdown_markdown(rows: list[dict]) -> str:
    lines = [
        f"The touchdown alone, validation split ({rows[0]['episodes']} touchdowns per row):"
        f" the hierarchy centred {TOUCHDOWN_HEIGHT} m over the pad after 20 s over the deck,"
        " in each timing it was chosen among:",
        "",
        "| test | touchdown | landed | touchdowns | over 1 m/s | mean impact (m/s) | mean waits |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        lines.append(
            f"| {row['test']} | {row['variant']} | {row['landed']} | {row['touchdowns']}"
            f" | {row['over_limit']}"
            f" | {row['mean_impact_speed']:.2f} | {row['mean_waits']:.1f} |"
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
