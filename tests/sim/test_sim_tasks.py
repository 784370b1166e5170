"""The task suite: coverage of the paper's skills and activities, and every success predicate."""

import collections

import numpy as np
import pytest

from roboagent_study.experts.check import EXPERT_SLACK, level_for, run_task
from roboagent_study.sim.levels import sample_episode
from roboagent_study.sim.tasks import ACTIVITIES, SKILLS, TASKS, TRAIN_TASKS
from roboagent_study.sim.world import KitchenWorld


def test_suite_matches_the_paper():
    assert len(TRAIN_TASKS) == 38
    assert {TASKS[t].skill for t in TRAIN_TASKS} == set(SKILLS)
    assert len(ACTIVITIES) == 6
    for activity, names in ACTIVITIES.items():
        for n in names:
            assert TASKS[n].split == "train" and activity in TASKS[n].activities
    splits = collections.Counter(t.split for t in TASKS.values())
    assert splits["L4"] == 3 and splits["plasticity"] == 1 and splits["L3"] >= 2
    assert len({TASKS[t].instruction for t in TRAIN_TASKS}) == 38


def test_instructions_come_from_the_released_list(released_sentences):
    matched = [t for t in TRAIN_TASKS if TASKS[t].instruction in released_sentences]
    assert len(matched) >= 34


@pytest.fixture(scope="module")
def world():
    return KitchenWorld()


@pytest.mark.parametrize("name", list(TASKS))
def test_success_false_at_reset_true_after_expert(world, name):
    task = TASKS[name]
    level = level_for(name, "L1")
    for seed in (0, 1, 2):   # a sampled start may be unlucky; the expert must succeed on most
        rng = np.random.default_rng(seed)
        state = sample_episode(world, task, level, rng)
        assert not task.success(world, state), f"{name} is already solved at reset (seed {seed})"
        ok, _ = run_task(world, task, state, rng, task.horizon + EXPERT_SLACK)
        if ok:
            return
    pytest.fail(f"the expert failed {name} on seeds 0, 1 and 2")
