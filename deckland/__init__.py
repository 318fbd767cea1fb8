"""deckland: autonomous drone landing on the moving deck of a surface vessel, from its camera."""

from deckland.envs import ENV_IDS, TASKS, register_envs

__version__ = "0.1.0"

register_envs()


def __getattr__(name: str):
    # ``deckland.load_model`` is the zoo's, loaded on first use: importing the simulator
    # alone (``deckland.sim``) does not load the agents.
    if name == "load_model":
        from deckland.agents.zoo import load_model

        return load_model
    raise AttributeError(f"module 'deckland' has no attribute {name!r}")


__all__ = ["ENV_IDS", "TASKS", "__version__", "load_model"]
