"""Bad values on the command line: one argparse error naming the argument, before any
work; every command and option is documented in its help, with its default."""

import re

import pytest

from deckland.cli import build_parser, main


@pytest.mark.parametrize(
    ("argv", "named"),
    [
        (["eval", "random", "--episodes", "0"], "argument --episodes: must be >= 1, got 0"),
        (["eval", "random", "--episodes", "-3"], "argument --episodes: must be >= 1, got -3"),
        (["eval", "random", "--seed", "-1"], "argument --seed: must be >= 0, got -1"),
        (["fly", "--seeds", "0"], "argument --seeds: must be >= 1, got 0"),
        (["fly", "--rate", "0"], "argument --rate: must be > 0, got 0"),
        (["fly", "--workers", "0"], "argument --workers: must be >= 1, got 0"),
        (["play", "--episodes", "-1"], "argument --episodes: must be >= 1, got -1"),
        (["episode", "--fps", "0"], "argument --fps: must be > 0, got 0"),
        (["episode", "--fps", "-5"], "argument --fps: must be > 0, got -5"),
        (["episode", "--frame-hz", "-1"], "argument --frame-hz: must be >= 0, got -1"),
        (["episode", "--fps", "nan"], "argument --fps: must be a finite number"),
        (["episode", "--video", "run.avi"], "argument --video: .* must end in .mp4 or .gif"),
        (["bench", "--episodes", "1.5"], "argument --episodes: must be an integer, got '1.5'"),
        (["train", "detection", "--out", "r", "--steps", "0"], "argument --steps: must be >= 1"),
        (["train", "detection", "--out", "r", "--preset", "x"], "argument --preset: invalid"),
        (["train", "detection", "--out", "r", "--resume", "--force"], "not allowed with"),
    ],
)
def test_a_bad_value_is_one_error_naming_the_argument(argv, named, capsys):
    with pytest.raises(SystemExit) as stopped:
        main(argv)
    assert stopped.value.code == 2
    error = capsys.readouterr().err.strip().splitlines()[-1]
    assert error.startswith(f"deckland {argv[0]}: error: ")
    assert re.search(named, error), error


@pytest.mark.parametrize("command", ["bench", "marker-study", "render", "fly", "train", "demo"])
def test_an_output_path_that_is_a_file_fails_before_any_work(command, tmp_path, capsys):
    taken = tmp_path / "taken"
    taken.write_text("a file the user wants kept")
    argv = [command, "--out", str(taken)] + (["detection"] if command == "train" else [])
    with pytest.raises(SystemExit):
        main(argv)
    assert "is a file, not a folder" in capsys.readouterr().err
    assert taken.read_text() == "a file the user wants kept"


def test_an_unwritable_output_folder_fails_before_any_work(tmp_path, capsys):
    if _is_root():
        pytest.skip("root may write anywhere, so no folder is unwritable to it")
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        with pytest.raises(SystemExit):
            main(["bench", "--out", str(locked / "results")])
        assert "is not writable" in capsys.readouterr().err
    finally:
        locked.chmod(0o700)


def _is_root() -> bool:
    import os

    return hasattr(os, "geteuid") and os.geteuid() == 0


def _commands():
    parser = build_parser()
    (sub,) = [a for a in parser._actions if a.dest == "command"]
    return parser, sub.choices


def test_the_top_level_help_lists_every_command():
    parser, commands = _commands()
    text = parser.format_help()
    for name in commands:
        assert f"\n    {name}" in text, name
        assert f"``{name}``" in parser.description, f"{name} is missing from the overview"


def test_every_option_has_help_and_shows_its_default():
    _, commands = _commands()
    for name, command in commands.items():
        for action in command._actions:
            if action.dest == "help":
                continue
            assert action.help, f"deckland {name} {action.option_strings or action.dest}: no help"
            if action.option_strings and action.default not in (None, False):
                # argparse wraps long defaults at hyphens: compare without the white space.
                text = "".join(command.format_help().split())
                shown = "".join(f"(default: {action.default})".split())
                assert shown in text, (name, action.option_strings)


def test_an_output_folder_under_a_file_fails_before_any_work(tmp_path, capsys):
    (tmp_path / "taken").write_text("kept")
    with pytest.raises(SystemExit):
        main(["marker-study", "--out", str(tmp_path / "taken" / "results")])
    assert "is a file, so" in capsys.readouterr().err


@pytest.mark.skipif(not __import__("os").path.isdir("/proc/self"), reason="needs Linux /proc")
def test_a_folder_no_file_can_be_made_in_is_refused_even_for_root(capsys):
    """Permission bits say root may write anywhere; /proc takes no new files all the same."""
    with pytest.raises(SystemExit):
        main(["episode", "--video", "/proc/episode.mp4"])
    assert "'/proc' is not writable" in capsys.readouterr().err
