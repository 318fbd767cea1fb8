"""``deckland bench``'s report: thesis-style tables, per-test tables, bar charts, curves."""

from __future__ import annotations

import csv
import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from deckland import checks, files
from deckland.agents.zoo import MODEL_DIR, registry
from deckland.bench.suites import PROTOCOL_VERSION, SUITES
from deckland.bench.thesis import TABLES, THESIS_NAME, THESIS_TESTS
from deckland.sim.texture_sets import texture_names
from deckland.viz.plots import pyplot, save

MANY_TEXTURES = 6
"""Tests drawn over at least this many grounds get a per-texture table."""


def _fmt(value) -> str:
    """A figure for a table, or – when there is none."""
    return "–" if value is None else f"{value:.2f}"


def _thesis(agent: str, figures: dict):
    """The thesis's figure for our agent, if it reports one."""
    return figures.get(THESIS_NAME.get(agent, ""))


def overall(results: list[dict], suite: str, tests) -> dict[str, tuple[float, float]]:
    """Per agent: mean success over ``tests`` of ``suite`` and the std across textures."""
    by_agent = defaultdict(list)
    for r in results:
        if r["suite"] == suite and r["test"] in tests:
            by_agent[r["agent"]].append(r)
    table = {}
    for agent, rows in by_agent.items():
        rates = [r["success_rate"] for r in rows]
        textures = [v for r in rows for v in r["per_texture"].values()]
        table[agent] = (float(np.mean(rates)), float(np.std(textures)))
    return table


def protocol_line(results: list[dict]) -> str:
    """The results' protocol version, hash and split, as the report and the README's
    summaries of it open, so that a reader can tell whether two tables flew the same
    tests and seeds."""
    split = results[0].get("split", "test") if results else "test"
    fingerprint = results[0].get("protocol", "–") if results else "–"
    return f"Protocol v{PROTOCOL_VERSION}, hash `{fingerprint}`, **{split}** split"


def markdown(results: list[dict], episodes: int | None = None) -> str:
    """The report's text: the thesis tables, per-test tables and per-texture tables
    (``episodes``: per test; None: as the results ran them)."""
    agents = list(dict.fromkeys(r["agent"] for r in results))
    suites = [s for s in SUITES if any(r["suite"] == s for r in results)]
    split = results[0].get("split", "test") if results else "test"
    lines = [
        "# deckland benchmark",
        "",
        protocol_line(results)
        + (
            " (training textures, its own seeds: for choosing, not for reporting)"
            if split == "validation"
            else ""
        )
        + ".",
        "",
        f"{_episodes_per_test(results, episodes)}, the same seeds for every agent. Success"
        " rate; the"
        " thesis's figure in brackets where it reports one; ± is the standard deviation"
        " across textures.",
        "",
    ]
    for suite in suites:
        if suite not in TABLES:
            continue
        title, tests, thesis = TABLES[suite]
        table = overall(results, suite, tests)
        lines += [f"## {title}", "", "| agent | ours | thesis |", "|---|---|---|"]
        for agent in agents:
            if agent in table:
                mean, std = table[agent]
                lines.append(
                    f"| {agent} | {mean:.2f} ± {std:.2f} | {_fmt(_thesis(agent, thesis))} |"
                )
        lines.append("")
    for suite in suites:
        tests = _tests_run(results, suite)
        present = [
            a for a in agents if any(r["agent"] == a and r["suite"] == suite for r in results)
        ]
        cell = {(r["agent"], r["test"]): r for r in results if r["suite"] == suite}
        lines += [
            f"## {suite}: per test",
            "",
            "Success [its 95 % Wilson interval] (thesis); mean steps to success; ends off"
            " the target (triggers or descents outside the zone, landings off the pad).",
            "",
            "| test | " + " | ".join(present) + " |",
            "|---|" + "---|" * len(present),
        ]
        for test in tests:
            row = [test]
            for agent in present:
                r = cell.get((agent, test))
                if r is None:
                    row.append("")
                    continue
                thesis = _thesis(agent, THESIS_TESTS.get(suite, {}).get(test, {}))
                steps = r["mean_steps_to_success"]
                low, high = r["success_ci95"]
                row.append(
                    f"{r['success_rate']:.2f} [{low:.2f}–{high:.2f}]"
                    + (f" ({thesis:.2f})" if thesis is not None else "")
                    + f"; {'–' if steps is None else f'{steps:.1f}'}; {r['off_target_ends']}"
                )
            lines.append("| " + " | ".join(row) + " |")
        lines.append("")
        lines.append(f"![{suite}]({suite}.png)")
        lines.append("")
        lines += _per_texture_tables(suite, tests, present, cell)
        lines += _touchdown_table(suite, tests, present, cell)
    return "\n".join(lines) + "\n"


def _tests_run(results: list[dict], suite: str) -> list[str]:
    """The suite's tests that these results hold, in the suite's order."""
    ran = {r["test"] for r in results if r["suite"] == suite}
    return [t.name for t in SUITES[suite] if t.name in ran]


def _touchdown_table(suite: str, tests, agents, cell) -> list[str]:
    """How the touchdowns of a landing suite went: where, how hard, how steep."""
    rows = [
        (test, agent, cell[(agent, test)])
        for test in tests
        for agent in agents
        if cell.get((agent, test), {}).get("touchdowns")
    ]
    if not rows:
        return []
    lines = [
        f"### {suite}: touchdowns",
        "",
        "Over the episodes that touched down: mean distance from the pad centre, mean and"
        " highest speed towards the surface (the deck's motion counted), mean deck tilt; the"
        " failed touchdowns: off the marker, or on it but too hard or on too steep a deck.",
        "",
        "| test | agent | touchdowns | error (m) | impact speed (m/s) | highest (m/s) |"
        " tilt (°) | off the pad | too hard or steep |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for test, agent, r in rows:
        lines.append(
            f"| {test} | {agent} | {r['touchdowns']} | {_fmt(r['mean_touchdown_error'])} |"
            f" {_fmt(r['mean_impact_speed'])} | {_fmt(r['max_impact_speed'])} |"
            f" {_fmt(r['mean_touchdown_tilt'])} | {r.get('off_pad', '–')} |"
            f" {r.get('too_hard_or_steep', '–')} |"
        )
    return lines + [""]


def _per_texture_tables(suite: str, tests, agents, cell) -> list[str]:
    """Per texture, for the suite's first test drawn over many grounds (its headline test:
    uniform textures, the static pad): where each agent fails, to read beside ``deckland
    pad-visibility``. One table per suite keeps the report short."""
    for test in tests:
        rows = [cell[(a, test)] for a in agents if (a, test) in cell]
        if not rows:
            continue
        # The test's grounds, not only those its episodes happened to draw.
        textures = sorted(
            set(texture_names(rows[0]["env_kwargs"].get("textures", "test")))
            | {t for r in rows for t in r["per_texture"]}
        )
        if len(textures) >= MANY_TEXTURES:
            break
    else:
        return []
    episodes = max(r["episodes"] for r in rows)
    lines = [
        f"### {suite}, {test}: per texture",
        "",
        f"Success on each ground ({_episodes_per_ground(episodes, len(textures))}).",
        "",
        "| texture | " + " | ".join(agents) + " |",
        "|---|" + "---|" * len(agents),
    ]
    for texture in textures:
        values = [cell.get((a, test), {}).get("per_texture", {}).get(texture) for a in agents]
        lines.append(f"| {texture} | " + " | ".join(_fmt(v) for v in values) + " |")
    return lines + [""]


def _episodes_per_test(results: list[dict], episodes: int | None) -> str:
    """How many episodes each test ran, in words: one count, or each suite's."""
    if episodes is not None:
        return f"{episodes} episodes per test"
    by_suite = {}
    for r in results:
        by_suite.setdefault(r["suite"], set()).add(r["episodes"])
    counts = {n for found in by_suite.values() for n in found}
    if len(counts) <= 1:
        return f"{next(iter(counts), 0)} episodes per test"
    return "Episodes per test: " + ", ".join(
        f"{'/'.join(map(str, sorted(found)))} in {suite}" for suite, found in by_suite.items()
    )


def _episodes_per_ground(episodes: int, grounds: int) -> str:
    """How many episodes each ground's figure rests on, in words."""
    # A rounded mean would say "about 0 episodes each" when there are fewer than grounds.
    if episodes < grounds:
        plural = "s" if episodes > 1 else ""
        return (
            f"{episodes} episode{plural} over {grounds} grounds: fewer than one each, so most"
            " figures rest on one episode or none (–)"
        )
    return (
        f"{episodes} episodes over {grounds} grounds, about {round(episodes / grounds)} each,"
        " so read large gaps only"
    )


def bar_chart(results: list[dict], suite: str, path: Path) -> Path:
    """Grouped bars (tests × agents) as thesis figures 5.13/5.14/5.16/5.18; thesis ticks."""
    plt = pyplot()
    tests = _tests_run(results, suite)
    agents = list(dict.fromkeys(r["agent"] for r in results if r["suite"] == suite))
    cell = {(r["agent"], r["test"]): r for r in results if r["suite"] == suite}
    fig, ax = plt.subplots(figsize=(max(6, 1.6 * len(tests)), 4))
    width = 0.8 / max(1, len(agents))
    for k, agent in enumerate(agents):
        x = np.arange(len(tests)) + (k - (len(agents) - 1) / 2) * width
        rates = [cell[(agent, t)]["success_rate"] if (agent, t) in cell else 0 for t in tests]
        ax.bar(x, rates, width, label=agent)
        thesis = [_thesis(agent, THESIS_TESTS.get(suite, {}).get(t, {})) for t in tests]
        marked = [(xi, v) for xi, v in zip(x, thesis, strict=True) if v is not None]
        if marked:
            ax.scatter(*zip(*marked, strict=True), marker="_", s=300, color="black", zorder=3)
    ax.set_xticks(np.arange(len(tests)), tests, rotation=15)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate")
    ax.set_title(f"{suite} (black ticks: the thesis's figure)")
    ax.legend(fontsize=8, ncol=min(4, len(agents)))
    return save(plt, fig, path)


def reward_curves(path: Path) -> Path | None:
    """Episode reward and success against steps of the shipped models' training logs."""
    curves = {}
    for name in registry():
        log = MODEL_DIR / f"{name}.curve.csv"
        if log.is_file():
            with log.open() as f:
                rows = list(csv.DictReader(f))
            curves[name] = rows
    if not curves:
        return None
    plt = pyplot()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for name, rows in curves.items():
        steps = [int(r["step"]) for r in rows]
        top.plot(steps, [float(r["episode_reward"]) for r in rows], label=name)
        bottom.plot(steps, [float(r["success_rate"]) for r in rows], label=name)
    top.set_ylabel("episode reward (last 100)")
    bottom.set_ylabel("training success (last 100)")
    bottom.set_xlabel("macro-steps")
    top.legend(fontsize=8)
    top.set_title("training of the shipped models")
    return save(plt, fig, path)


def write_report(results: list[dict], episodes: int | None, out: str | Path) -> Path:
    """Write ``results.json``, the bar charts and ``report.md`` into ``out``."""
    out = checks.output_folder("--out", out)
    out.mkdir(parents=True, exist_ok=True)
    files.write_text(out / "results.json", json.dumps(results, indent=2))
    text = markdown(results, episodes)
    for suite in SUITES:
        if any(r["suite"] == suite for r in results):
            bar_chart(results, suite, out / f"{suite}.png")
    if reward_curves(out / "reward_curves.png"):
        text += "## Training curves of the shipped models\n\n![curves](reward_curves.png)\n"
    return files.write_text(out / "report.md", text)
