"""Policy sources for the harness tests (importable by spawned workers: plain module, plain data)."""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from roboagent_study.evaluation.stand_ins import ExpertPolicy


class CountingExpert(ExpertPolicy):
    """The expert, counting resets and keeping the instruction embedding of every step."""

    def __init__(self):
        super().__init__()
        self.resets, self.langs = 0, []

    def reset(self):
        self.resets += 1
        super().reset()

    def act(self, obs):
        self.langs.append(np.array(obs["lang"], copy=True))
        return super().act(obs)


class CrashingExpert(ExpertPolicy):
    """The expert, except in ``crash_task``: there it kills its process (``hard``) or raises."""

    def __init__(self, crash_task: str, hard: bool):
        super().__init__()
        self.crash_task, self.hard = crash_task, hard

    def act(self, obs):
        if self._env.task.name == self.crash_task:
            if self.hard:
                os._exit(3)  # a segfault, as far as the parent can tell
            raise RuntimeError(f"policy failure in {self.crash_task}")
        return super().act(obs)


@dataclass(frozen=True)
class CrashingSource:
    crash_task: str
    hard: bool = True
    method: str = "expert"
    run: str = "crash_test"
    batched: bool = False

    def build(self):
        return CrashingExpert(self.crash_task, self.hard)


class RecordingPolicy:
    """Holds still and keeps a copy of every observation it receives."""

    name = "recording"

    def __init__(self):
        self.seen: list[dict] = []
        self.resets = 0

    def reset(self):
        self.resets += 1

    def act(self, obs):
        self.seen.append({k: np.array(v, copy=True) for k, v in obs.items()})
        return np.concatenate([obs["qp_arm"], [0.0]]).astype(np.float32)


class InProcessSource:
    """Hands out one prebuilt policy object (in-process runs only: workers=1)."""

    def __init__(self, policy, method: str = "recording", run: str = "test", batched: bool = False):
        self.policy, self.method, self.run, self.batched = policy, method, run, batched

    def build(self):
        return self.policy
