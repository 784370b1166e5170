"""Recording demonstrations *with* the simulator's ground-truth segmentation, to measure masks.

The augmenter never sees what is recorded here beyond a normal RoboSet trial: the segmentation
maps are returned separately and only :mod:`augment.metrics` reads them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..constants import CAMERAS
from ..data.roboset import ATTR_INSTRUCTION, ATTR_SCENE, ATTR_SEED, ATTR_SKILL, ATTR_TASK, ATTR_TRAJECTORY_ID, \
    TrialData

#: Bodies that make up a fixture's interaction object (the moving part the gripper holds).
FIXTURE_BODIES = {"drawer": ("drawer",), "oven": ("oven_door",), "toaster": ("toaster_lever",)}


@dataclass
class GroundTruth:
    """Simulator segmentation of a recorded trial (for measurement only).

    seg: camera -> (N, H, W) int32 geom id per pixel (-1 background).
    robot_geoms, object_geoms: (ngeom,) bool, geoms of the robot / of the interaction object.
    """

    seg: dict[str, np.ndarray]
    robot_geoms: np.ndarray
    object_geoms: np.ndarray

    def _classes(self, cam: str, which: np.ndarray) -> np.ndarray:
        s = self.seg[cam]
        return which[np.maximum(s, 0)] & (s >= 0)

    def robot(self, cam: str) -> np.ndarray:
        """(N, H, W) bool true robot pixels."""
        return self._classes(cam, self.robot_geoms)

    def object(self, cam: str) -> np.ndarray:
        """(N, H, W) bool true interaction-object pixels."""
        return self._classes(cam, self.object_geoms)


def geom_classes(model, obj: str) -> tuple[np.ndarray, np.ndarray]:
    """(robot, object) bool masks over the model's geoms; ``obj`` a task's object."""
    from ..sim.robot import ROBOT_BODY_PREFIX

    bodies = set(FIXTURE_BODIES.get(obj, (obj,)))
    names = [model.body(int(model.geom_bodyid[g])).name for g in range(model.ngeom)]
    robot = np.array([n.startswith(ROBOT_BODY_PREFIX) for n in names])
    objm = np.array([n in bodies for n in names])
    return robot, objm


def record_episode(task_name: str, seed: int, image_hw: tuple[int, int] = (96, 168), level: str = "train",
                   max_steps: int | None = None, world=None, renderer=None) -> tuple[TrialData, GroundTruth]:
    """Roll out the scripted expert of ``task_name`` and record it as a RoboSet trial plus truth.

    Step t logs the observation (images, depth, joint angles, gripper opening) and the action
    taken from it, as the RoboHive logger does. ``max_steps`` defaults to twice the horizon.
    """
    from ..experts import make_expert
    from ..sim.levels import sample_episode
    from ..sim.render import MultiCamRenderer
    from ..sim.tasks import get_task
    from ..sim.world import KitchenWorld

    task = get_task(task_name)
    world = world or KitchenWorld()
    rng = np.random.default_rng(seed)
    state = sample_episode(world, task, level, rng)
    expert = make_expert(task, world, rng, state)
    own_renderer = renderer is None
    renderer = renderer or MultiCamRenderer(world.model, *image_hw)
    limit = max_steps or 2 * task.horizon
    log: dict[str, list] = {k: [] for k in ("ctrl", "qp", "qv", "qe", "ve", "pose")}
    rgb = {c: [] for c in CAMERAS}
    dep = {c: [] for c in CAMERAS}
    seg = {c: [] for c in CAMERAS}
    try:
        for _ in range(limit):
            frames = renderer.render(world.data)
            ids = renderer.render(world.data, segmentation=True)
            for c in CAMERAS:
                rgb[c].append(frames[c][0])
                dep[c].append(frames[c][1])
                seg[c].append(ids[c])
            log["qp"].append(world.qp_arm)
            log["qv"].append(world.qv_arm)
            log["qe"].append(world.gripper_opening)
            log["ve"].append(world.gripper_velocity)
            log["pose"].append(np.concatenate([world.ee_pos, world.ee_quat]))
            action = expert.act()
            log["ctrl"].append(action)
            world.set_ctrl(action[:7], action[7])
            world.step()
            if task.update is not None:
                task.update(world, state)
            if expert.done:
                break
        solved = float(task.success(world, state))
    finally:
        if own_renderer:
            renderer.close()
    ctrl = np.asarray(log["ctrl"])
    n = len(ctrl)
    attrs = {ATTR_TASK: task.name, ATTR_INSTRUCTION: task.instruction, ATTR_SKILL: task.skill,
             ATTR_SEED: int(seed), ATTR_TRAJECTORY_ID: f"{task.name}/seed{seed}"}
    scene = str(state.get("scene", ""))
    if scene.startswith("scene_"):
        attrs[ATTR_SCENE] = int(scene.split("_")[1])
    trial = TrialData(
        ctrl_arm=ctrl[:, :7], ctrl_ee=ctrl[:, 7:8], qp_arm=np.asarray(log["qp"]), qv_arm=np.asarray(log["qv"]),
        qp_ee=np.asarray(log["qe"]), qv_ee=np.asarray(log["ve"]), time=np.arange(n) * 0.2,
        pose_ee=np.asarray(log["pose"]), solved=solved,
        attrs=attrs,
        **{f"rgb_{c}": np.stack(rgb[c]) for c in CAMERAS},
        **{f"d_{c}": np.stack(dep[c]) for c in CAMERAS},
    )
    robot_g, obj_g = geom_classes(world.model, task.obj)
    return trial, GroundTruth({c: np.stack(seg[c]) for c in CAMERAS}, robot_g, obj_g)
