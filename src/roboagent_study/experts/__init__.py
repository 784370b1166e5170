"""Scripted experts for every task of the suite."""

from .base import Expert, Style
from .skills import plan_for


def make_expert(task, world, rng, state=None, style=None) -> Expert:
    """An expert that solves ``task`` from the current state of ``world``."""
    return Expert(world, plan_for(task), rng, state=state, style=style)


__all__ = ["Expert", "Style", "make_expert", "plan_for"]
