"""Stand-in policies for the harness: the scripted expert (an oracle) and a do-nothing baseline.

Both speak the evaluation interface (``reset()``, ``act(obs) -> (8,) action``). The expert is
*privileged*: it reads the simulator, so the rollout hands it the env (``bind_env``) before each
``reset``. It stands in for a trained policy in the harness's tests and gives an upper bound on
what the tasks allow; ``hold`` keeps the arm where it starts and shows which tasks succeed
without any motion (a task whose start state already satisfies its success predicate).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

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


#: Methods that need no checkpoint.
STAND_INS = {"expert": ExpertPolicy, "hold": HoldPolicy}
