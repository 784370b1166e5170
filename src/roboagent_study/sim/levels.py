"""Generalization levels as episode samplers (paper, "Generalization Axes"), nested.

Each level keeps every change of the one before it and adds its own (``LEVEL_CHANGES``):

train  the training distribution: the 10 training scenes, training pose jitter and lighting.
L1     object poses / orientations beyond the training jitter, and lighting beyond training.
L2     L1's changes + unseen background textures + 2-4 unseen distractor objects.
L3     L2's changes + new tasks: new object-skill combinations with objects of new appearance
       (the held-out tasks; the plasticity task's object takes its L3 appearance).
L4     a kitchen never seen (other layout, textures and lighting), with L1's pose and light
       changes; 3 tasks.
"""

from __future__ import annotations

import numpy as np

from .robot import HOME_QPOS
from .scenes import L2_DISTRACTORS, L2_TABLES, L2_WALLS, L3_RECOLOURS, SCENES, TRAIN_SCENES
from .tasks import LEVELS, Task, activity_start
from .world import KitchenWorld

#: What each level changes from the training distribution (each level nests the one before).
LEVEL_CHANGES = {
    "train": (),
    "L1": ("poses", "lighting"),
    "L2": ("poses", "lighting", "backgrounds", "distractors"),
    "L3": ("poses", "lighting", "backgrounds", "distractors", "objects"),
    "L4": ("poses", "lighting", "kitchen"),
}
#: Pose-noise scale of training and of the levels that change poses.
TRAIN_JITTER, NEW_POSE_JITTER = 1.0, 1.6
#: Key-light intensity scale and offset (m): training, and levels that change lighting.
TRAIN_LIGHT_SCALE = (0.9, 1.1)
NEW_LIGHT_SCALE, NEW_LIGHT_OFFSET = (0.55, 1.45), 0.4
#: Table spots for distractors, clear of every task's workspace.
DISTRACTOR_SPOTS = ((0.20, 0.30), (0.78, 0.02), (0.45, -0.62), (0.80, 0.45))


def jitter(level: str) -> float:
    """Pose-noise scale of ``level`` (1.0 = training)."""
    return NEW_POSE_JITTER if "poses" in LEVEL_CHANGES[level] else TRAIN_JITTER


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
    changes = LEVEL_CHANGES[level]
    if task.scene is not None:
        sc = SCENES[task.scene]
    elif scene is not None:
        if scene not in SCENES:
            raise ValueError(f"unknown scene {scene!r}; valid: {sorted(SCENES)}")
        sc = SCENES[scene]
    else:
        sc = TRAIN_SCENES[int(rng.integers(len(TRAIN_SCENES)))]
    table = wall = None
    light_scale, light_offset = float(rng.uniform(*TRAIN_LIGHT_SCALE)), (0.0, 0.0)
    if "lighting" in changes:
        light_scale = float(rng.uniform(*NEW_LIGHT_SCALE))
        light_offset = tuple(rng.uniform(-NEW_LIGHT_OFFSET, NEW_LIGHT_OFFSET, 2))
    if "backgrounds" in changes:
        table, wall = str(rng.choice(L2_TABLES)), str(rng.choice(L2_WALLS))
    world.park_all()
    world.apply_scene(sc, table=table, wall=wall, light_scale=light_scale, light_offset=light_offset)
    if "objects" in changes:
        for obj, colours in L3_RECOLOURS.items():
            world.recolour(obj, colours)
    q0 = np.asarray(HOME_QPOS) + rng.normal(0.0, 0.02, 7)
    world.reset_robot(q0, gripper=0.0)
    for joint in ("drawer_slide", "oven_door_hinge", "toaster_plunger"):
        world.set_joint(joint, 0.0)
    world.forward()
    setup = activity_start(activity) if activity else task.setup
    state = setup(world, rng, jitter(level))
    distractors = list(sc.distractors)
    if "distractors" in changes:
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
