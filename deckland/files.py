"""Atomic writes: a file is written beside its target and renamed over it, so a crash or
a kill mid-write leaves the old file whole (or no file), never half of one."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path in ``path``'s folder to write to; on success it replaces ``path``
    (``os.replace``, atomic on POSIX and Windows), on an error it is removed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # The target's suffix stays last: matplotlib, OpenCV and ffmpeg pick the format by it.
    handle, name = tempfile.mkstemp(
        dir=path.parent, prefix=f".{path.stem}.tmp-", suffix=path.suffix
    )
    os.close(handle)
    tmp = Path(name)
    try:
        yield tmp
        # mkstemp makes the file private (0600); the target gets the usual permissions.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        with open(tmp, "rb") as written:
            os.fsync(written.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def is_temporary(path: str | Path) -> bool:
    """Whether ``path`` is an atomic write still in progress (or left by a killed one)."""
    name = Path(path).name
    return name.startswith(".") and ".tmp-" in name


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return write_bytes(path, text.encode())


class Interrupted(Exception):
    """SIGINT or SIGTERM stopped a long job after it saved what it had done; the message
    says where it is and how to continue."""
