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


def test_the_butter_does_not_creep_out_of_a_closed_hand(world):
    # With the default contact softness the pinched butter crept down the pads 10 mm in 5 s held
    # still (now about 2 mm), and a long carry ended with it falling out of the hand.
    sample_episode(world, get_task("place_butter_table"), "L1", np.random.default_rng(0))
    hang = world.obj_pos("butter")[2] - world.ee_pos[2]
    q = world.qp_arm
    for _ in range(25):   # 5 s at 5 Hz
        world.set_ctrl(q, 1.0)
        world.step()
    assert world.held("butter")
    crept = hang - (world.obj_pos("butter")[2] - world.ee_pos[2])
    assert crept < 0.004, f"the butter crept {crept * 1000:.1f} mm down the fingers"


@pytest.mark.parametrize("seed", [0, 5, 16])
def test_baking_prep_carries_the_butter_to_the_table_without_dropping_it(world, seed):
    # These carries are long (the free spot lies across the table): the butter crept out of the
    # pinch and fell 4-6 cm onto the table, which the set-down check rightly refuses.
    result = activity_episode("baking_prep", seed, "L1", world)
    assert result["success"], result
