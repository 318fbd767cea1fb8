"""deckland: autonomous drone landing on the moving deck of a surface vessel, from its camera."""

from deckland.agents.zoo import load_model
from deckland.envs import ENV_IDS, TASKS, register_envs

__version__ = "0.1.0"

register_envs()

__all__ = ["ENV_IDS", "TASKS", "__version__", "load_model"]
