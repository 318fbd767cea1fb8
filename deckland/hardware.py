"""What this machine's CPU can do: its model, cores and vector units, read at run time
(machines differ: some have AVX-512 and AMX, others only AVX2)."""

from __future__ import annotations

import functools
import os
import platform
from pathlib import Path

UNITS = (("AVX2", "avx2"), ("AVX-512", "avx512f"), ("AMX", "amx_tile"))
"""Vector units worth naming, with the /proc/cpuinfo flag that says a CPU has each."""


@functools.cache
def _cpuinfo() -> tuple[str, frozenset[str]]:
    model = platform.processor() or platform.machine()
    flags: frozenset[str] = frozenset()
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        for line in cpuinfo.read_text().splitlines():
            if line.startswith("model name") and model in ("", platform.machine()):
                model = line.split(":", 1)[1].strip()
            if line.startswith("flags") and not flags:
                flags = frozenset(line.split(":", 1)[1].split())
    return model, flags


def units() -> list[str]:
    """The vector units of :data:`UNITS` this CPU has (none known off Linux)."""
    flags = _cpuinfo()[1]
    return [name for name, flag in UNITS if flag in flags]


def has_amx() -> bool:
    """Whether the CPU has AMX tiles: only there is bf16 autocast faster than fp32."""
    return "AMX" in units()


def describe() -> str:
    """The CPU in words: model, cores and vector units."""
    found = units()
    return f"{_cpuinfo()[0]}, {os.cpu_count()} cores" + (f", {'/'.join(found)}" if found else "")
