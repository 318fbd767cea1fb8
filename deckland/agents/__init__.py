"""Agents for the landing tasks, behind one small interface (``Agent``)."""

from deckland.agents.base import Agent, RandomAgent

__all__ = ["Agent", "RandomAgent"]
