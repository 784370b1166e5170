"""Activities play end to end: each task's end state is a valid start for the next."""

import pytest

from roboagent_study.experts.check import activity_episode
from roboagent_study.sim.tasks import ACTIVITIES
from roboagent_study.sim.world import KitchenWorld


@pytest.mark.parametrize("activity", list(ACTIVITIES))
def test_activity_chains(activity):
    world = KitchenWorld()
    results = [activity_episode(activity, seed, "L1", world) for seed in (0, 1)]
    assert any(r["success"] for r in results), results
