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


def one_drone_world(texture_folder, **config):
    """A one-drone ``World`` without command noise or drift over the first image of
    ``texture_folder``, reset with the drone 10 m up at the origin; ``config``: more
    ``WorldConfig`` fields."""
    from deckland.sim.texture_sets import texture_names
    from deckland.sim.world import World, WorldConfig

    world = World(1, WorldConfig(command_noise=False, drift=False, **config))
    name = texture_names(str(texture_folder))[0]
    origin = np.array([[0.0, 0.0, 10.0]])
    world.reset(np.array([0]), np.random.default_rng(0), origin, np.array([0.0]), [name], [None])
    return world
