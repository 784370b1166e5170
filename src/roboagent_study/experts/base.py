"""Scripted experts: a plan of end-effector waypoints, replayed in joint space through IK.

An expert is a generator of *segments* (move, grip, hold, follow a path). It is closed-loop:
the generator reads the world when it builds the next segment, so the end state of one task
(wherever the object ended up) is a valid start for the next. Each control step the segment
gives an end-effector target, IK turns it into 7 joint targets, and the action is
``[q_1..q_7, gripper]`` -- exactly what the policy will have to output.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Iterator

import numpy as np

from ..sim.ik import top_down_quat
from ..sim.world import KitchenWorld

DT = 0.2  # seconds per control step (5 Hz)
#: The most any joint target moves in one control step (rad; 1.75 rad/s, under the Panda's
#: 2.1-2.6 rad/s). Near a singularity a small hand motion can ask for a large joint motion; a
#: target jumping further is approached over several steps, so the arm never swings (and never
#: shakes a held object loose).
MAX_JOINT_STEP = 0.35
#: Steps spent approaching one target before the plan moves on to the next (never stalls).
MAX_APPROACH_STEPS = 6


@dataclass
class Move:
    """Straight line to ``pos`` with the gripper at ``yaw``/``pitch``, at ``speed`` m/s."""

    pos: np.ndarray
    yaw: float
    grip: float
    speed: float = 0.15
    pitch: float = 0.0
    min_steps: int = 1


@dataclass
class Grip:
    """Close (1) or open (0) the gripper in place over ``steps`` control steps."""

    value: float
    steps: int = 3


@dataclass
class Hold:
    steps: int = 1


@dataclass
class Path:
    """Follow ``fn(s) -> position`` for s in (0, 1] over ``steps`` steps (e.g. a door's arc)."""

    fn: Callable[[float], np.ndarray]
    steps: int
    yaw: float
    grip: float
    pitch: float = 0.0


@dataclass
class Style:
    """How one demonstration varies, as teleoperators do (drawn once per episode, seeded).

    speed: multiplies every segment's speed.
    pause_prob: chance of a 1-3 step pause after a segment.
    offset: lateral jitter of approach points (metres, std).
    approach: extra height of pre-grasp points (metres).
    flip: grasp symmetric objects from the other side (yaw + pi).
    side: +1 / -1, which side a detour goes around.
    """

    speed: float = 1.0
    pause_prob: float = 0.0
    offset: float = 0.0
    approach: float = 0.08
    flip: bool = False
    side: int = 1

    @classmethod
    def sample(cls, rng: np.random.Generator) -> "Style":
        return cls(speed=float(rng.uniform(0.8, 1.25)), pause_prob=float(rng.uniform(0.0, 0.25)),
                   offset=0.004, approach=float(rng.uniform(0.06, 0.11)), flip=bool(rng.random() < 0.5),
                   side=int(rng.choice([-1, 1])))


@dataclass
class ExpertContext:
    world: KitchenWorld
    rng: np.random.Generator
    style: Style
    state: dict = field(default_factory=dict)   # the task's state (targets sampled at setup)


class Expert:
    """Runs a skill plan; ``act()`` returns the next 8-d action, ``done`` when the plan ended."""

    def __init__(self, world: KitchenWorld, plan: Callable[[ExpertContext], Iterator], rng: np.random.Generator,
                 state: dict | None = None, style: Style | None = None):
        self.world = world
        self.ik = world.ik
        self.ctx = ExpertContext(world, rng, style or Style.sample(rng), state or {})
        self._segments = plan(self.ctx)
        self._steps: Iterator | None = None
        self.q_cmd = world.data.ctrl[world.arm_act].copy()
        self.grip_cmd = 1.0 - float(world.data.ctrl[world.finger_act[0]] / 0.04)
        pos, quat = self.ik.fk(self.q_cmd)
        self.pos_cmd, self.quat_cmd = pos, quat
        self.done = False
        self.ik_error = 0.0
        self._pending: tuple | None = None   # a target still being approached (MAX_JOINT_STEP)
        self._approach = 0

    def _segment_steps(self, seg) -> Iterator[tuple[np.ndarray, np.ndarray, float]]:
        style = self.ctx.style
        if isinstance(seg, Move):
            start = self.pos_cmd.copy()
            target = np.asarray(seg.pos, float)
            quat0, quat1 = self.quat_cmd.copy(), top_down_quat(seg.yaw, seg.pitch)
            dist = np.linalg.norm(target - start)
            n = max(seg.min_steps, int(np.ceil(dist / (seg.speed * style.speed * DT))))
            for i in range(1, n + 1):
                s = i / n
                s = 0.5 - 0.5 * np.cos(np.pi * s)   # ease in/out, as a hand does
                yield start + s * (target - start), _slerp(quat0, quat1, s), seg.grip
        elif isinstance(seg, Grip):
            for i in range(1, seg.steps + 1):
                yield self.pos_cmd, self.quat_cmd, self.grip_cmd + (seg.value - self.grip_cmd) * i / seg.steps
        elif isinstance(seg, Hold):
            for _ in range(seg.steps):
                yield self.pos_cmd, self.quat_cmd, self.grip_cmd
        elif isinstance(seg, Path):
            quat0, quat1 = self.quat_cmd.copy(), top_down_quat(seg.yaw, seg.pitch)
            n = max(1, int(round(seg.steps / style.speed)))
            for i in range(1, n + 1):
                s = i / n
                yield np.asarray(seg.fn(s), float), _slerp(quat0, quat1, min(1.0, 3 * s)), seg.grip
        else:
            raise TypeError(f"unknown segment {seg!r}")
        if style.pause_prob and self.ctx.rng.random() < style.pause_prob:
            for _ in range(int(self.ctx.rng.integers(1, 3))):
                yield self.pos_cmd, self.quat_cmd, self.grip_cmd

    def act(self) -> np.ndarray:
        while self._pending is None:
            if self._steps is None:
                try:
                    seg = next(self._segments)
                except StopIteration:
                    self.done = True
                    return np.concatenate([self.q_cmd, [self.grip_cmd]])
                self._steps = self._segment_steps(seg)
            try:
                self._pending = next(self._steps)
            except StopIteration:
                self._steps = None
        pos, quat, grip = self._pending
        q, err = self.ik.solve(pos, quat, self.q_cmd)
        jump = float(np.abs(q - self.q_cmd).max())
        if jump > MAX_JOINT_STEP:   # part of the way now, the same target next step
            q = self.q_cmd + (q - self.q_cmd) * (MAX_JOINT_STEP / jump)
            self._approach += 1
        if jump <= MAX_JOINT_STEP or self._approach >= MAX_APPROACH_STEPS:   # reached, or move on
            self._pending, self._approach = None, 0
            self.ik_error = max(self.ik_error, err)
        self.q_cmd, self.grip_cmd = q, float(grip)
        self.pos_cmd, self.quat_cmd = np.asarray(pos, float), np.asarray(quat, float)
        return np.concatenate([q, [grip]])


def _slerp(q0: np.ndarray, q1: np.ndarray, s: float) -> np.ndarray:
    d = float(np.dot(q0, q1))
    if d < 0:
        q1, d = -q1, -d
    if d > 0.9995:
        q = q0 + s * (q1 - q0)
        return q / np.linalg.norm(q)
    th = np.arccos(d)
    return (np.sin((1 - s) * th) * q0 + np.sin(s * th) * q1) / np.sin(th)
