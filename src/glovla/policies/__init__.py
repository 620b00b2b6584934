"""Policies: the one interface every policy implements, and its implementations."""

from glovla.policies.base import BasePolicy, Policy, check_actions

__all__ = ["BasePolicy", "Policy", "check_actions"]
