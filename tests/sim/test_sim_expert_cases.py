"""Starts that once defeated the experts, kept as regression cases (seeds from the 50-seed check)."""

import numpy as np
import pytest

from roboagent_study.experts.check import activity_episode, expert_episode
from roboagent_study.sim.levels import sample_episode
from roboagent_study.sim.tasks import ACTIVITIES, get_task
from roboagent_study.sim.world import KitchenWorld


@pytest.fixture(scope="module")
def world():
    return KitchenWorld()


@pytest.mark.parametrize("seed", [5, 20, 40])
def test_a_bowl_held_at_an_angle_goes_into_the_far_drawer(world, seed):
    # These bowls lie turned ~0.7 rad: turning the lug all the way to straight-out on the way to
    # the drawer pinned the wrist, the arm swung onto another branch and shook the bowl loose.
    result = expert_episode("place_bowl_drawer", "L1", seed, world)
    assert result["success"], result


def test_cleaning_up_leaves_the_drawer_open_away_from_the_jar(world):
    first = get_task(ACTIVITIES["cleaning_up"][0])
    for seed in range(8):
        sample_episode(world, first, "L1", np.random.default_rng(seed), activity="cleaning_up")
        assert world.joint("drawer_slide") > 0.1, f"seed {seed}: drawer at {world.joint('drawer_slide'):.3f}"


@pytest.mark.parametrize("seed", [8, 20])
def test_cleaning_up_closes_the_drawer_after_capping_the_jar(world, seed):
    result = activity_episode("cleaning_up", seed, "L1", world)
    assert result["success"], result
