"""The one validation layer: every option's value is checked here, by the command line
(as argparse types) and by the Python API alike, before any work starts.

Each check returns the value (converted) or raises ``ValueError`` with one line that
names the option, the value and what it must be.
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path


def integer(name: str, value, minimum: int | None = None) -> int:
    """``value`` as an int (``True`` and ``3.9`` are refused, not converted), ``>= minimum``."""
    if isinstance(value, bool) or not isinstance(value, int | str) and not _is_integral(value):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    try:
        number = int(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an integer, got {value!r}") from None
    if minimum is not None and number < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {number}")
    return number


def _is_integral(value) -> bool:
    # numpy integers count as integers; numpy floats do not.
    return hasattr(value, "__index__")


def number(name: str, value, minimum: float | None = None, above: float | None = None) -> float:
    """``value`` as a finite float, ``>= minimum`` or ``> above``."""
    if isinstance(value, bool):
        raise ValueError(f"{name} must be a number, got {value!r}")
    try:
        result = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(result):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if minimum is not None and result < minimum:
        raise ValueError(f"{name} must be >= {minimum:g}, got {result:g}")
    if above is not None and result <= above:
        raise ValueError(f"{name} must be > {above:g}, got {result:g}")
    return result


def positive_int(name: str, value) -> int:
    """An integer >= 1 (episodes, seeds to fly, workers, steps)."""
    return integer(name, value, minimum=1)


def seed(name: str, value) -> int:
    """A random seed: an integer >= 0 (numpy refuses negative seeds)."""
    return integer(name, value, minimum=0)


def positive_number(name: str, value) -> float:
    """A finite number > 0 (rates, frames per second, seconds)."""
    return number(name, value, above=0.0)


def optional(check: Callable, name: str, value, **limits):
    """``value`` checked by ``check`` (e.g. :func:`positive_number`), or None where it is
    None: an option that is off."""
    return None if value is None else check(name, value, **limits)


def output_folder(name: str, path: str | Path) -> Path:
    """A folder that can be written: it exists as a folder or can be made. Checked before
    any work, so a long job does not fail at its end."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{name} {str(path)!r} is a file, not a folder: name a folder")
    _check_writable(name, path)
    return path


def output_file(name: str, path: str | Path, suffixes: tuple[str, ...] = ()) -> Path:
    """A file that can be written (its folder exists or can be made), with one of
    ``suffixes`` when given."""
    path = Path(path)
    if suffixes and path.suffix.lower() not in suffixes:
        raise ValueError(
            f"{name} {str(path)!r} must end in {' or '.join(suffixes)}, got {path.suffix or 'none'}"
        )
    if path.is_dir():
        raise ValueError(f"{name} {str(path)!r} is a folder: name a file inside it")
    _check_writable(name, path.parent, path)
    return path


def _check_writable(name: str, folder: Path, target: Path | None = None) -> None:
    """The nearest existing ancestor of ``folder`` is a writable folder (and ``target``,
    when it exists, is writable)."""
    existing = folder
    while not existing.exists():
        if existing.parent == existing:
            break
        existing = existing.parent
    if not existing.is_dir():
        raise ValueError(f"{name}: {str(existing)!r} is a file, so {str(folder)!r} cannot be made")
    if not os.access(existing, os.W_OK | os.X_OK) or not _can_create_in(existing):
        raise ValueError(f"{name}: {str(existing)!r} is not writable; choose another path")
    if target is not None and target.exists() and not os.access(target, os.W_OK):
        raise ValueError(f"{name}: {str(target)!r} is not writable; choose another path")


def _can_create_in(folder: Path) -> bool:
    """Whether a file can really be made in ``folder`` (permission bits do not tell for
    root, or for /proc, a read-only mount or a full disk)."""
    try:
        with tempfile.TemporaryFile(dir=folder):
            return True
    except OSError:
        return False


def for_argparse(check: Callable, name: str) -> Callable[[str], object]:
    """``check`` as an argparse ``type``: its message becomes the parser's one-line error
    (``deckland eval: error: argument --episodes: must be >= 1, got 0``)."""

    def convert(text: str):
        try:
            return check(name, text)
        except ValueError as error:
            # argparse names the argument itself.
            message = str(error).removeprefix(f"{name} ").removeprefix(f"{name}: ")
            raise argparse.ArgumentTypeError(message) from None

    convert.__name__ = check.__name__  # argparse names the type in its messages
    return convert
