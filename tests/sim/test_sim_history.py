"""An episode's physics does not depend on what the world ran before it."""

import numpy as np

from roboagent_study.experts.check import EXPERT_SLACK, run_task
from roboagent_study.sim.levels import sample_episode
from roboagent_study.sim.tasks import get_task
from roboagent_study.sim.world import KitchenWorld


def _final_state(world, name, seed):
    task = get_task(name)
    rng = np.random.default_rng(seed)
    state = sample_episode(world, task, "L1", rng)
    run_task(world, task, state, rng, task.horizon + EXPERT_SLACK)
    return world.data.qpos.copy()


def test_an_episode_replays_exactly_after_other_episodes():
    fresh = _final_state(KitchenWorld(), "slide_close_drawer", 3)
    used = KitchenWorld()
    _final_state(used, "place_bowl_drawer", 1)   # leaves the drawer, bowl and arm moving
    _final_state(used, "flap_open_oven", 2)
    np.testing.assert_array_equal(_final_state(used, "slide_close_drawer", 3), fresh)
