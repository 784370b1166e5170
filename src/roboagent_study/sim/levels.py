"""Generalization levels as episode samplers (paper, "Generalization Axes").

train  the training distribution: the 10 training scenes, training pose jitter.
L1     object poses / orientations and lighting beyond the training jitter.
L2     unseen background textures + 2-4 unseen distractor objects.
L3     held-out tasks (new object-skill combinations, objects of new appearance).
L4     a kitchen never seen (other layout, textures and lighting); 3 tasks.
"""

from __future__ import annotations

import numpy as np

from .robot import HOME_QPOS
from .scenes import L2_DISTRACTORS, L2_TABLES, L2_WALLS, SCENES, TRAIN_SCENES
from .tasks import LEVELS, Task, activity_start
from .world import KitchenWorld

#: Pose-noise scale of each level (1.0 = training).
JITTER = {"train": 1.0, "L1": 1.6, "L2": 1.0, "L3": 1.0, "L4": 1.0}
#: Table spots for distractors, clear of every task's workspace.
DISTRACTOR_SPOTS = ((0.20, 0.30), (0.78, 0.02), (0.45, -0.62), (0.80, 0.45))


def check_level(task: Task, level: str) -> None:
    if level not in LEVELS:
        raise ValueError(f"unknown level {level!r}; valid levels: {LEVELS}")
    if task.split == "L4" and level not in ("L4",):
        raise ValueError(f"task {task.name!r} belongs to the unseen kitchen: use level 'L4'")
    if level == "L4" and task.split != "L4":
        raise ValueError(f"level L4 evaluates the unseen kitchen's tasks (l4_*), not {task.name!r}")
    if level == "L3" and task.split not in ("L3", "plasticity"):
        raise ValueError(f"level L3 evaluates held-out tasks; {task.name!r} is a {task.split} task")
    if task.split == "L3" and level not in ("L3",):
        raise ValueError(f"held-out task {task.name!r} is only evaluated at level 'L3'")


def sample_episode(world: KitchenWorld, task: Task, level: str, rng: np.random.Generator,
                   scene: str | None = None, activity: str | None = None) -> dict:
    """Lay out one episode of ``task`` at ``level``; returns the task state.

    With ``activity``, the episode starts the whole activity (whose first task is ``task``).
    """
    check_level(task, level)
    jitter = JITTER[level]
    if task.scene is not None:
        sc = SCENES[task.scene]
    elif scene is not None:
        if scene not in SCENES:
            raise ValueError(f"unknown scene {scene!r}; valid: {sorted(SCENES)}")
        sc = SCENES[scene]
    else:
        sc = TRAIN_SCENES[int(rng.integers(len(TRAIN_SCENES)))]
    table = wall = None
    light_scale, light_offset = float(rng.uniform(0.9, 1.1)), (0.0, 0.0)
    if level == "L1":
        light_scale = float(rng.uniform(0.55, 1.45))
        light_offset = tuple(rng.uniform(-0.4, 0.4, 2))
    if level == "L2":
        table, wall = str(rng.choice(L2_TABLES)), str(rng.choice(L2_WALLS))
    world.park_all()
    world.apply_scene(sc, table=table, wall=wall, light_scale=light_scale, light_offset=light_offset)
    q0 = np.asarray(HOME_QPOS) + rng.normal(0.0, 0.02, 7)
    world.reset_robot(q0, gripper=0.0)
    for joint in ("drawer_slide", "oven_door_hinge", "toaster_plunger"):
        world.set_joint(joint, 0.0)
    world.forward()
    setup = activity_start(activity) if activity else task.setup
    state = setup(world, rng, jitter)
    distractors = list(sc.distractors)
    if level == "L2":
        k = int(rng.integers(2, 5))
        distractors = list(rng.choice(L2_DISTRACTORS, size=k, replace=False))
    spots = rng.permutation(len(DISTRACTOR_SPOTS))
    for name, s in zip(distractors, spots):
        x, y = DISTRACTOR_SPOTS[s]
        world.place(name, (x + rng.uniform(-0.02, 0.02), y + rng.uniform(-0.02, 0.02), 0.0), rng.uniform(-np.pi, np.pi))
    world.step(40)  # let placed objects settle
    state.setdefault("start_z", {})
    state["scene"], state["level"], state["step"] = sc.name, level, 0
    return state
