"""The Gymnasium environment: one task of the RoboPen kitchen at one generalization level.

Observation (dict): ``rgb_left``, ``rgb_right``, ``rgb_top``, ``rgb_wrist`` uint8 (H, W, 3);
``qp_arm`` float32 (7,); ``qp_ee`` float32 (1,) gripper opening (1 = open). With
``depth=True`` also ``d_<cam>`` float32 (H, W) metres.
Action (8,): 7 joint-position targets (rad) + gripper command (0 = open, 1 = closed), at 5 Hz.
``info``: ``success``, ``instruction``, ``task``, ``level``, ``scene``.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..constants import ACTION_DIM, ARM_DOF, CAMERAS, DEPTH_KEYS, QP_ARM, QP_EE, RGB_KEYS
from .levels import check_level, sample_episode
from .render import MultiCamRenderer
from .starts import record_start
from .tasks import Task, get_task
from .world import SUBSTEPS, KitchenWorld

#: Default image size (height, width): RoboSet's 240x424 aspect (1.78), small enough for CPU
#: training. Sides divisible by 8: 96x168 is 4x slower to train than 96x160 on the CPU (odd
#: feature-map sizes fall off the fast convolution path).
DEFAULT_IMAGE_HW = (72, 128)


class RoboPenKitchenEnv(gym.Env):
    """``gymnasium.make("roboagent_study/RoboPenKitchen-v0", task=NAME, level="L1")``.

    task: a task name from ``roboagent-study tasks``.
    level: train / L1 / L2 / L3 / L4 (see ``sim.levels``).
    image_size: (height, width) of every camera.
    cameras: which cameras to render (all four by default).
    depth: also return depth images.
    scene: force one scene by name (default: drawn per episode by the level's sampler).
    horizon: steps before truncation (default: the task's own horizon).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 5}

    def __init__(self, task: str = "slide_open_drawer", level: str = "L1", image_size=DEFAULT_IMAGE_HW,
                 cameras=CAMERAS, depth: bool = False, scene: str | None = None, horizon: int | None = None,
                 render_mode: str | None = None):
        self.task: Task = get_task(task)
        check_level(self.task, level)
        h, w = int(image_size[0]), int(image_size[1])
        if h < 8 or w < 8:
            raise ValueError(f"image_size must be at least 8x8, got {image_size}")
        unknown = [c for c in cameras if c not in CAMERAS]
        if unknown:
            raise ValueError(f"unknown cameras {unknown}; valid: {CAMERAS}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.level, self.scene_name, self.image_size = level, scene, (h, w)
        self.cameras, self.depth, self.render_mode = tuple(cameras), depth, render_mode
        self._horizon = horizon
        self.world = KitchenWorld()
        self._renderer: MultiCamRenderer | None = None
        lo = np.concatenate([self.world.arm_lo, [0.0]]).astype(np.float32)
        hi = np.concatenate([self.world.arm_hi, [1.0]]).astype(np.float32)
        self.action_space = spaces.Box(lo, hi, (ACTION_DIM,), np.float32)
        obs = {RGB_KEYS[c]: spaces.Box(0, 255, (h, w, 3), np.uint8) for c in self.cameras}
        if depth:
            obs.update({DEPTH_KEYS[c]: spaces.Box(0.0, np.inf, (h, w), np.float32) for c in self.cameras})
        obs[QP_ARM] = spaces.Box(-np.pi * 2, np.pi * 2, (ARM_DOF,), np.float32)
        obs[QP_EE] = spaces.Box(-0.1, 1.1, (1,), np.float32)
        self.observation_space = spaces.Dict(obs)
        self.state: dict = {}
        self._last_frames: dict | None = None

    # ------------------------------------------------------------------------------------
    @property
    def horizon(self) -> int:
        return self._horizon or self.task.horizon

    @property
    def renderer(self) -> MultiCamRenderer:
        if self._renderer is None:
            self._renderer = MultiCamRenderer(self.world.model, *self.image_size, cameras=self.cameras,
                                              depth=self.depth)
        return self._renderer

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Options: ``task``, ``level``, ``scene`` (override the env's), ``activity`` (start a whole
        activity whose first task is ``task``; continue it with ``switch_task``)."""
        super().reset(seed=seed)
        options = options or {}
        if "task" in options:
            self.task = get_task(options["task"])
        if "level" in options:
            self.level = options["level"]
        check_level(self.task, self.level)
        self.state = sample_episode(self.world, self.task, self.level, self.np_random,
                                    scene=options.get("scene", self.scene_name), activity=options.get("activity"))
        self.world.forward()
        return self._obs(), self._info(False)

    def switch_task(self, name: str) -> str:
        """Continue the episode with another task (the next of an activity); returns its instruction."""
        task = get_task(name)
        self.task = task
        self.state = record_start(self.world, {"scene": self.state.get("scene"), "level": self.level, "step": 0})
        return task.instruction

    def step(self, action):
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (ACTION_DIM,):
            raise ValueError(f"action must have shape ({ACTION_DIM},), got {action.shape}")
        if not np.all(np.isfinite(action)):
            raise ValueError(f"action contains NaN or inf: {action}")
        action = np.clip(action, self.action_space.low, self.action_space.high)
        self.world.set_ctrl(action[:ARM_DOF], action[ARM_DOF])
        self.world.step(SUBSTEPS)
        self.state["step"] = self.state.get("step", 0) + 1
        if self.task.update is not None:
            self.task.update(self.world, self.state)
        success = bool(self.task.success(self.world, self.state))
        truncated = self.state["step"] >= self.horizon and not success
        return self._obs(), float(success), success, truncated, self._info(success)

    def _obs(self) -> dict:
        frames = self.renderer.render(self.world.data)
        self._last_frames = frames
        obs = {}
        for cam in self.cameras:
            rgb, depth = frames[cam]
            obs[RGB_KEYS[cam]] = rgb
            if self.depth:
                obs[DEPTH_KEYS[cam]] = depth
        obs[QP_ARM] = self.world.qp_arm.astype(np.float32)
        obs[QP_EE] = np.array([self.world.gripper_opening], np.float32)
        return obs

    def _info(self, success: bool) -> dict:
        return {"success": success, "instruction": self.task.instruction, "task": self.task.name,
                "level": self.level, "scene": self.state.get("scene")}

    def render(self):
        if self._last_frames is None:
            self._obs()
        return np.concatenate([self._last_frames[c][0] for c in self.cameras], axis=1)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
