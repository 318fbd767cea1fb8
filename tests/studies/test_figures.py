"""``deckland figures``: each measure lands in docs/figures with what made it, and the
README's blocks take the new tables while the rest of the README stays as it was."""

import pytest

from deckland.bench.suites import PROTOCOL_VERSION
from deckland.studies.figures import Settings, regenerate, update_readme

QUICK = Settings(sea_episodes=1, sea_seconds=4.0)


def test_a_measure_is_written_with_its_date_machine_commit_and_command(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text(
        "intro\n<!-- figures:sea-states -->\nold table\n<!-- /figures:sea-states -->\noutro\n"
    )
    (path,) = regenerate(["sea-states"], tmp_path / "docs", readme, QUICK, progress=lambda _: 0)
    text = path.read_text()
    assert path == tmp_path / "docs" / "figures" / "sea-states.md"
    assert "*Measured 20" in text and "cores" in text and "commit `" in text
    assert "`deckland sea-states --episodes 1 --seconds 4`" in text
    assert "| STANAG 4154 limit |" in text
    new = readme.read_text()
    assert new.startswith("intro\n<!-- figures:sea-states -->\n") and new.endswith(
        "<!-- /figures:sea-states -->\noutro\n"
    )
    assert "old table" not in new and text in new


def test_a_block_without_a_measured_file_is_left_alone(tmp_path):
    readme = tmp_path / "README.md"
    original = "<!-- figures:speed -->\nkept\n<!-- /figures:speed -->\n"
    readme.write_text(original)
    (tmp_path / "figures").mkdir()
    assert update_readme(readme, tmp_path / "figures") == []
    assert readme.read_text() == original


def test_an_unknown_measure_is_refused_before_any_work(tmp_path):
    with pytest.raises(ValueError, match="unknown figures \\['nope'\\]; valid: sea-states"):
        regenerate(["nope"], tmp_path, None)
    assert not (tmp_path / "figures").exists()


def test_against_the_thesis_a_test_is_ahead_only_when_its_whole_interval_is():
    from deckland.studies.figures import against_thesis

    def result(test, low, high):
        return {
            "suite": "detection",
            "test": test,
            "agent": "detection-multi",
            "success_rate": (low + high) / 2,
            "success_ci95": [low, high],
        }

    rows = against_thesis(
        [
            result("uniform textures", 0.88, 0.97),  # thesis 0.91: inside the interval
            result("mosaic", 0.0, 0.04),  # thesis 0.84
            result("corrupted marker", 0.85, 0.95),  # thesis 0.81
            result("no such test", 0.0, 1.0),
            {
                **result("usv-static", 0.96, 1.0 - 1e-12),
                "suite": "floating-detection",
                "agent": "ar-tracker",
            },
        ]
    ).splitlines()[2:]
    # The last: 100/100 against the thesis's 1.00, its Wilson bound a float hair under it.
    verdicts = [row.rsplit("|", 2)[1].strip() for row in rows]
    assert verdicts == ["level", "behind", "ahead", "level"]


def test_every_measure_gives_named_files_with_their_command(monkeypatch):
    """Each producer returns (file name, command, text) triples (a bare pair once made a
    full `deckland figures` run stop half-way); the measuring itself is stubbed here."""
    from deckland.bench import model_targets
    from deckland.studies import figures, speed

    monkeypatch.setattr(model_targets, "evaluate_models", lambda episodes: [])
    monkeypatch.setattr(model_targets, "markdown", lambda rows, episodes: "| models |\n")
    monkeypatch.setattr(speed, "bench_speed", lambda: {})
    monkeypatch.setattr(speed, "format_speed", lambda result: "one env  1,000 steps/s\n")
    monkeypatch.setattr(speed, "bench_updates", lambda: [])
    monkeypatch.setattr(speed, "format_updates", lambda rows: "batch 64  200 ms\n")
    for produce in (figures.shipped_models, figures.speed):
        made = produce(Settings())
        assert all(len(item) == 3 for item in made), made
        for name, command, text in made:
            assert name in {"models", "speed"} and command.startswith("deckland ") and text
    (speed_file,) = figures.speed(Settings())
    assert speed_file[2].startswith("```text\n")  # aligned columns stay aligned in a page


def test_the_runs_figures_are_measured_only_when_named(tmp_path, monkeypatch):
    from deckland.studies import figures

    assert set(figures.NEEDS_RUNS) <= set(figures.FIGURES)
    assert not set(figures.NEEDS_RUNS) & set(figures.default_figures())
    monkeypatch.chdir(tmp_path)  # a checkout with no runs: the figure says how to make them
    with pytest.raises(ValueError, match=r"bash scripts/train_models.sh detection-multi"):
        figures.recipes(Settings())


def test_the_ppo_baseline_figure_reads_a_finished_run_and_names_the_command(tmp_path):
    """Without a finished ``train-sb3`` run the figure says how to make one; with one, it
    reads the run's summary and its evaluation and training curves, and plots them."""
    import json

    from deckland.studies.sb3_baseline import SB3_RECIPE, plot_curve, run_record

    with pytest.raises(ValueError, match=f"deckland train-sb3 --config {SB3_RECIPE}"):
        run_record(tmp_path)
    config = {"eval_sea_states": [0, 1], "eval_winds": [0.0], "eval_episodes": 6}
    (tmp_path / "config.json").write_text(json.dumps({**config, "sea_state": 3, "wind": 6.0}))
    (tmp_path / "summary.json").write_text(json.dumps({"steps": 2048, "best": 0.5}))
    rows = ["step,name,value", "0,eval/success,0.25", "1024,eval/success,0.5"]
    rows += [f"{k},train/success,{k % 2}" for k in range(300)]
    rows.append("5,pretrain/value_loss,0.1")
    (tmp_path / "scalars.csv").write_text("\n".join(rows) + "\n")
    record = run_record(tmp_path)
    assert record["eval"] == [(0, 0.25), (1024, 0.5)] and len(record["train"]) == 300
    assert record["summary"]["best"] == 0.5
    assert plot_curve(record, tmp_path / "curve.png").stat().st_size > 0


def test_the_sea_tables_command_repeats_their_run(monkeypatch):
    """The command above the sea tables, run as it is written, benchmarks the same agents
    on the same suite; the README's landing table has a column pair per landing agent."""
    import shlex

    from deckland.bench import report, runner
    from deckland.cli import build_parser
    from deckland.studies import figures

    ran = {}

    def fake_bench(agents, suites, episodes, workers=None):
        ran.update(agents=agents, suites=suites)
        return [
            {
                "agent": a,
                "suite": "sea-landing",
                "test": "sea state 0",
                "success_rate": 0.5,
                "success_ci95": (0.4, 0.6),
                "off_pad": 1,
                "too_hard_or_steep": 2,
                "split": "test",
                "protocol": "0123abcd",
            }
            for a in agents
        ]

    monkeypatch.setattr(runner, "run_bench", fake_bench)
    monkeypatch.setattr(report, "markdown", lambda results, episodes: "# t\n\nbody\n")
    (full, command, _), (_, _, summary) = figures.bench_sea(Settings())
    args = build_parser().parse_args(shlex.split(command)[1:])
    assert args.agents.split(",") == ran["agents"] == list(figures.SEA_AGENTS)
    assert args.suite == "sea" and ran["suites"] == ["sea"]
    protocol, _, header, _, row = summary.splitlines()
    assert protocol == f"Protocol v{PROTOCOL_VERSION}, hash `0123abcd`, **test** split."
    for agent in figures.SEA_LANDING_COLUMNS:
        assert f"| {agent} |" in header
    assert row.count("0.50 [0.40–0.60]") == len(figures.SEA_LANDING_COLUMNS)
    # The thesis's landing table keeps its own agents: the PPO baseline flies at sea only.
    thesis_header = figures._landing_rows(fake_bench(["hierarchy"], ["sea"], None), "sea-landing")[
        0
    ]
    assert "ppo-marine" not in thesis_header and "| hierarchy-marine |" in thesis_header
    args = build_parser().parse_args(["bench", "--suite", "sea"])
    assert args.agents.split(",") == list(figures.BENCH_AGENTS)


def test_the_readme_summaries_name_the_bench_runs_protocol(monkeypatch):
    """The README's results tables come from one bench run each, and say which protocol
    (its version and hash) and which split it flew."""
    from deckland.studies import figures

    def result(suite, test):
        return {"agent": "hierarchy", "suite": suite, "test": test, "success_rate": 1.0,
                "success_ci95": (0.9, 1.0), "off_pad": 0, "too_hard_or_steep": 0,
                "per_texture": {}, "split": "test", "protocol": "0123abcd"}  # fmt: skip

    results = [result("sea-landing", "sea state 0"), result("landing", "static pad")]
    monkeypatch.setattr(figures, "_bench", lambda *args: ("deckland bench", results, "report"))
    summaries = {name: text for name, _, text in figures.bench_sea(Settings())}
    summaries |= {name: text for name, _, text in figures.bench_thesis(Settings())}
    for name in ("readme-sea", "readme-thesis"):
        expected = f"Protocol v{PROTOCOL_VERSION}, hash `0123abcd`, **test** split.\n"
        assert summaries[name].startswith(expected)


def test_the_commit_stamp_marks_changed_code_but_not_the_docs_a_measure_writes(
    tmp_path, monkeypatch
):
    """A plot or table this command writes into docs/ (or the README) leaves the stamp
    clean; a change to the measured code marks it ``+changes``."""
    import subprocess

    from deckland.studies.figures import commit

    monkeypatch.chdir(tmp_path)
    (tmp_path / "docs").mkdir()
    for name in ("code.py", "README.md", "docs/plot.png"):
        (tmp_path / name).write_text("first\n")
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run(["git", "init", "-q"], check=True)
    subprocess.run(["git", "add", "."], check=True)
    subprocess.run([*git, "commit", "-q", "-m", "first"], check=True)
    (tmp_path / "docs/plot.png").write_text("measured again\n")
    (tmp_path / "README.md").write_text("measured again\n")
    assert not commit().endswith("+changes")
    (tmp_path / "code.py").write_text("changed\n")
    assert commit().endswith("+changes")
