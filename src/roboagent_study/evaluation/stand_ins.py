"""Stand-in policies for the harness: the scripted expert (an oracle), a do-nothing baseline and
a random one.

All speak the evaluation interface (``reset()``, ``act(obs) -> (8,) action``). The expert is
*privileged*: it reads the simulator, so the rollout hands it the env (``bind_env``) before each
``reset``. It stands in for a trained policy in the harness's tests and gives an upper bound on
what the tasks allow; ``hold`` keeps the arm where it starts and shows which tasks succeed
without any motion (a task whose start state already satisfies its success predicate);
``random`` wanders the arm and flips the gripper at random and shows which tasks chance solves.
The task audit (``audit``) rolls out all three on every task and level.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

import zlib

from ..constants import ACTION_DIM, ARM_DOF, QP_ARM, QP_EE
from ..experts import make_expert


class ExpertPolicy:
    """The task's scripted expert, rebuilt from the env's world at every ``reset`` (episode start
    and task switch), so in an activity each task's expert starts from where the last one ended."""

    name = "expert"
    needs_language = False

    def __init__(self) -> None:
        self._env = None
        self._expert = None

    def bind_env(self, env) -> None:
        self._env = env

    def reset(self) -> None:
        if self._env is None:
            raise RuntimeError("ExpertPolicy needs the env: call bind_env(env) before reset()")
        env = self._env
        # The expert's style is drawn from the episode's own stream: same seed, same expert.
        rng = np.random.default_rng(int(env.np_random.integers(2**63)))
        self._expert = make_expert(env.task, env.world, rng, env.state)

    def act(self, obs: Mapping[str, Any]) -> np.ndarray:
        if self._expert is None:
            raise RuntimeError("call reset() before act()")
        return np.asarray(self._expert.act(), dtype=np.float32)


class HoldPolicy:
    """Holds the arm at its first observed joint positions and the gripper as it started."""

    name = "hold"
    needs_language = False

    def __init__(self) -> None:
        self._action: np.ndarray | None = None

    def reset(self) -> None:
        self._action = None

    def act(self, obs: Mapping[str, Any]) -> np.ndarray:
        return self.act_batch({k: np.asarray(obs[k])[None] for k in (QP_ARM, QP_EE)})[0]

    def act_batch(self, obs: Mapping[str, Any]) -> np.ndarray:
        """(N, 8) for N lockstep envs: the positions seen at the first call, held."""
        if self._action is None:
            qp = np.asarray(obs[QP_ARM], np.float32).reshape(-1, ARM_DOF)
            opening = np.asarray(obs[QP_EE], np.float32).reshape(len(qp), -1)[:, 0]
            a = np.zeros((len(qp), ACTION_DIM), np.float32)
            a[:, :ARM_DOF] = qp
            a[:, ARM_DOF] = (opening < 0.5).astype(np.float32)  # keep an object that starts in hand
            self._action = a
        return self._action.copy()


class RandomPolicy:
    """A random walk of the joint targets (steps of ``step_rad`` per joint, kept within
    ``reach_rad`` of the measured joints so a blocked arm does not wind up), and a gripper that
    flips with probability ``flip_p`` each step; it starts like ``HoldPolicy``.

    Its noise is seeded by the first observation's joints, which the episode's scene seed fixes:
    a rerun, serial or in lockstep, reproduces every action.
    """

    name = "random"
    needs_language = False

    def __init__(self, step_rad: float = 0.12, reach_rad: float = 0.5, flip_p: float = 0.1) -> None:
        if step_rad <= 0 or reach_rad <= 0 or not 0.0 <= flip_p <= 1.0:
            raise ValueError(f"need step_rad > 0, reach_rad > 0, 0 <= flip_p <= 1; got {step_rad}, {reach_rad}, "
                             f"{flip_p}")
        self.step_rad, self.reach_rad, self.flip_p = step_rad, reach_rad, flip_p
        self._action: np.ndarray | None = None
        self._rngs: list[np.random.Generator] = []

    def reset(self) -> None:
        self._action, self._rngs = None, []

    def act(self, obs: Mapping[str, Any]) -> np.ndarray:
        return self.act_batch({k: np.asarray(obs[k])[None] for k in (QP_ARM, QP_EE)})[0]

    def act_batch(self, obs: Mapping[str, Any]) -> np.ndarray:
        """(N, 8) for N lockstep envs, each with its own noise stream."""
        qp = np.asarray(obs[QP_ARM], np.float32).reshape(-1, ARM_DOF)
        if self._action is None:
            self._action = HoldPolicy().act_batch(obs)
            self._rngs = [np.random.default_rng(zlib.crc32(q.tobytes())) for q in qp]
        a = self._action
        for i, rng in enumerate(self._rngs):
            target = a[i, :ARM_DOF] + rng.normal(0.0, self.step_rad, ARM_DOF)
            a[i, :ARM_DOF] = np.clip(target, qp[i] - self.reach_rad, qp[i] + self.reach_rad)
            if rng.random() < self.flip_p:
                a[i, ARM_DOF] = 1.0 - a[i, ARM_DOF]
        return a.copy()


#: Methods that need no checkpoint.
STAND_INS = {"expert": ExpertPolicy, "hold": HoldPolicy, "random": RandomPolicy}
