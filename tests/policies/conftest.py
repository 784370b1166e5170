"""Fixtures of the policy tests (CPU, one thread, seconds)."""

import pytest
import torch
from policy_testing import TINY

torch.set_num_threads(1)


@pytest.fixture
def tiny_params():
    return dict(TINY)


@pytest.fixture
def norm_stats():
    """Non-trivial statistics, so that (un)normalisation mistakes show."""
    return {
        "action_mean": [0.1 * i for i in range(8)], "action_std": [0.5 + 0.1 * i for i in range(8)],
        "qpos_mean": [-0.2 * i for i in range(7)], "qpos_std": [1.0 + 0.2 * i for i in range(7)],
    }
