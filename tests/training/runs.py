"""Tiny training runs for the tests: a config small enough to train in seconds."""

from deckland.training.config import config_from


def tiny(task="detection", steps=48, toml=None, **kw):
    """A run small enough for a test; ``toml``: a config file that sets the textures."""
    settings = {
        "task": task,
        "steps": steps,
        "num_envs": 4,
        "prefill": 16,
        "batch_size": 8,
        "update_every": 4,
        "target_sync": 16,
        "eval_every": 10**9,
        "checkpoint_every": 24,
        "replay_capacities": (100, 100, 400),
        "textures": None if toml else "single",
    }
    return config_from("cpu", toml, **{**settings, **kw})


def parameters(state):
    networks = [state.learner.online]
    if state.learner.average is not None:
        networks.append(state.learner.average)
    return [p.detach().clone() for net in networks for p in net.parameters()]
