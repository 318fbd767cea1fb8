"""Checks shared by several test modules."""

import numpy as np


def plain_data_problems(value, path: str = "state") -> list[str]:
    """Where ``value`` holds anything but plain data (numpy arrays of numbers, lists, dicts
    with str keys, str, int, float, bool, None), as "path: what" strings; [] when none."""
    if isinstance(value, np.ndarray):
        return [] if value.dtype != object else [f"{path}: an object array"]
    if isinstance(value, dict):
        problems = [f"{path}: key {key!r}" for key in value if not isinstance(key, str)]
        for key, item in value.items():
            problems += plain_data_problems(item, f"{path}[{key!r}]")
        return problems
    if isinstance(value, list):
        return [
            p for k, item in enumerate(value) for p in plain_data_problems(item, f"{path}[{k}]")
        ]
    if value is None or isinstance(value, (str, int, float, bool)):
        return []
    return [f"{path}: {type(value).__module__}.{type(value).__qualname__}"]


NO_TORCH = """
import sys

class NoTorch:
    def find_spec(self, name, path=None, target=None):
        if name == "torch" or name.startswith("torch."):
            # What a venv without torch raises: a ModuleNotFoundError naming the module.
            raise ModuleNotFoundError(f"No module named {name!r} (blocked)", name=name)
        return None

sys.meta_path.insert(0, NoTorch())
"""
"""Python source that makes torch unimportable, as in a venv without the 'learn' extra."""
