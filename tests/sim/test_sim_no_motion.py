"""No task is solved by standing still, and every start is drawn at random (issue 17, point 1)."""

import numpy as np
import pytest

from roboagent_study.sim.levels import sample_episode
from roboagent_study.sim.tasks import TASKS, get_task
from roboagent_study.sim.world import KitchenWorld


@pytest.fixture(scope="module")
def world():
    return KitchenWorld()


def hold_rollout(world, task, level, seed) -> bool:
    """What the ``hold`` stand-in does: the arm kept where it starts, the gripper as it started."""
    state = sample_episode(world, task, level, np.random.default_rng(seed))
    q, grip = world.qp_arm, float(world.gripper_opening < 0.5)
    for step in range(1, task.horizon + 1):
        world.set_ctrl(q, grip)
        world.step()
        state["step"] = step
        if task.update is not None:
            task.update(world, state)
        if task.success(world, state):
            return True
    return False


@pytest.mark.parametrize("level", ["L1", "L2"])
def test_the_toaster_is_not_plunged_by_standing_still(world, level):
    # The lever used to creep down through its friction and "succeed" at step 19 every time.
    task = get_task("plunge_toaster")
    for seed in range(3):
        assert not hold_rollout(world, task, level, seed), f"seed {seed}"
        assert world.joint("toaster_plunger") < 0.005


def test_the_toaster_start_is_drawn_at_random(world):
    task = get_task("plunge_toaster")
    spots = set()
    for seed in range(4):
        sample_episode(world, task, "L1", np.random.default_rng(seed))
        spots.add(tuple(np.round(world.site_pos("toaster_lever")[:2], 3)))
    assert len(spots) == 4, spots


def _own_level(task):
    return {"L3": "L3", "L4": "L4"}.get(task.split, "L1")


@pytest.mark.parametrize("name", list(TASKS))
def test_standing_still_solves_no_task(world, name):
    task = TASKS[name]
    assert not hold_rollout(world, task, _own_level(task), 0)


def _task_layout(world):
    """What a task's setup laid out: its objects' poses, the fixtures' joints and places."""
    objects = [np.concatenate([world.obj_pos(o), world.obj_quat(o)]) for o in sorted(world.placed)
               if not o.startswith("d_")]   # (distractors are the level's, not the task's)
    joints = [world.joint(j) for j in ("drawer_slide", "oven_door_hinge", "toaster_plunger")]
    fixtures = [world.fixture_pos(f) for f in ("cabinet", "oven", "toaster")]
    return np.concatenate([*objects, joints, *fixtures]) if objects else np.concatenate([joints, *fixtures])


@pytest.mark.parametrize("name", list(TASKS))
def test_every_task_draws_its_start(world, name):
    task = TASKS[name]
    scene = task.scene or "scene_1"   # the same scene: only the task's own draws differ
    layouts = []
    for seed in (0, 1):
        sample_episode(world, task, _own_level(task), np.random.default_rng(seed), scene=scene)
        layouts.append(_task_layout(world))
    assert not np.allclose(*layouts, atol=1e-3), f"{name} starts the same way for every seed"
