"""Policies behind one interface (``base.Policy``), built by name (``registry.make_policy``)."""

from roboagent_study.policies.registry import (
    available_policies,
    get_policy_class,
    make_config,
    make_policy,
    register_policy,
)

__all__ = ["available_policies", "get_policy_class", "make_config", "make_policy", "register_policy"]
