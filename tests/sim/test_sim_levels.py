"""Levels nest as the paper defines them, and L3 is a real held-out set (issue 17, points 3-4)."""

import numpy as np
import pytest

from roboagent_study.sim.kitchen import OBJECTS
from roboagent_study.sim.levels import LEVEL_CHANGES, sample_episode
from roboagent_study.sim.scenes import L2_DISTRACTORS, L2_TABLES, L3_OBJECT_APPEARANCES, SCENES
from roboagent_study.sim.tasks import TASKS, get_task, tasks_in_split
from roboagent_study.sim.world import KitchenWorld


@pytest.fixture(scope="module")
def world():
    return KitchenWorld()


def test_each_level_keeps_the_changes_of_the_one_before():
    order = ("train", "L1", "L2", "L3")
    for lower, higher in zip(order, order[1:]):
        assert set(LEVEL_CHANGES[lower]) < set(LEVEL_CHANGES[higher]), (lower, higher)
    assert set(LEVEL_CHANGES["L1"]) < set(LEVEL_CHANGES["L4"]) and "kitchen" in LEVEL_CHANGES["L4"]


def _light_ratio(world, state):
    return world.model.light_diffuse[world._lights[0]][0] / SCENES[state["scene"]].light[0]


def _sample(world, task, level, seeds):
    for seed in seeds:
        state = sample_episode(world, get_task(task), level, np.random.default_rng(seed))
        yield seed, state


@pytest.mark.parametrize("task,level", [("pick_cup_table", "L1"), ("pick_cup_table", "L2"),
                                        ("place_toast_oven", "L3"), ("pick_pot_table", "L3")])
def test_levels_above_l1_keep_l1s_lighting(world, task, level):
    ratios = [_light_ratio(world, s) for _, s in _sample(world, task, level, range(12))]
    assert min(ratios) < 0.85 or max(ratios) > 1.15, f"{level}: key light within training's 0.9-1.1x: {ratios}"


@pytest.mark.parametrize("level", ["L1", "L2"])
def test_levels_above_l1_keep_l1s_poses(world, level):
    # The cup's table spot spreads +-5 cm sideways in training; beyond training, further.
    ys = [world.obj_pos("cup")[1] for _ in _sample(world, "pick_cup_table", level, range(20))]
    assert max(np.abs(ys)) > 0.055, f"{level}: the cup stays within training's spread: {np.round(ys, 3)}"


def test_l3_keeps_l2s_backgrounds_and_distractors(world):
    for _, state in _sample(world, "place_toast_oven", "L3", range(4)):
        table = world.model.geom_matid[world.ids.geom("table")]
        assert table in {world.ids.material(m) for m in L2_TABLES}
        assert len([d for d in world.placed if d in L2_DISTRACTORS]) >= 2


def test_the_plasticity_task_meets_a_new_look_of_its_object_at_l3(world):
    toast = world.ids.geom("toast_body")
    looks = {}
    for level in ("L1", "L2", "L3"):
        sample_episode(world, get_task("place_toast_oven"), level, np.random.default_rng(0))
        looks[level] = tuple(world.model.geom_rgba[toast])
    assert looks["L1"] == looks["L2"] != looks["L3"]
    sample_episode(world, get_task("place_toast_oven"), "L1", np.random.default_rng(1))
    assert tuple(world.model.geom_rgba[toast]) == looks["L1"], "the L3 look outlived its episode"


def test_l3_is_large_enough_to_measure():
    l3 = tasks_in_split("L3")
    assert len(l3) >= 8
    assert len({TASKS[t].skill for t in l3}) >= 5
    seen = {(TASKS[t].obj, TASKS[t].skill) for t in tasks_in_split("train")}
    assert not [t for t in l3 if (TASKS[t].obj, TASKS[t].skill) in seen], "an L3 task repeats a training combination"
    trained_objects = {TASKS[t].obj for t in tasks_in_split("train")}
    for t in l3:
        assert TASKS[t].obj not in trained_objects and TASKS[t].obj in L3_OBJECT_APPEARANCES, t


def test_every_held_out_appearance_is_an_object_of_the_kitchen():
    assert set(L3_OBJECT_APPEARANCES) <= set(OBJECTS)
    for obj, words in L3_OBJECT_APPEARANCES.items():
        assert len(words.split()) >= 3, f"{obj}: say its colour and material"
