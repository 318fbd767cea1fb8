"""deckland: autonomous drone landing on the moving deck of a surface vessel, from its camera."""

from deckland.envs import ENV_IDS, register_envs

__version__ = "0.1.0"

register_envs()


def load_model(name: str, seed: int = 0):
    """A shipped trained model (``"detection-marine"``, …) or a model file, as a ready agent.

    Needs PyTorch (``pip install 'deckland[learn]'``); see ``deckland.agents.models``.
    """
    from deckland.agents.models import load_model as _load_model

    return _load_model(name, seed=seed)


__all__ = ["ENV_IDS", "__version__", "load_model"]
