"""Shared code of the policy-gradient notebook collection.

Importing the package registers ``ContinuousCartPole-v0`` with Gymnasium.
"""

from helpers.envs import ENV_ID, make, register

register()

__all__ = ["ENV_ID", "make", "register"]
