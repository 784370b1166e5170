"""Rolling out one episode (or a lockstep batch of episodes) and turning it into a result row.

The policy sees the env observation plus ``lang`` (384,) float32, the instruction embedding,
with blocked views zeroed (``conditions.mask_views``). A task episode ends at success
(``terminated``) or at the task's horizon (``truncated``). An activity episode issues its tasks'
instructions in order through ``env.switch_task``: when a task succeeds the next one starts with
a fresh horizon budget and a ``policy.reset()`` (its action chunks were conditioned on the last
instruction); the episode ends at the first task that runs out of time, or when all are done.

Time is split per episode into rendering (the env's camera renders), simulation (the rest of
``env.step``), reset (scene layout and settling, less its render) and policy (``act``), so
the harness can say where an evaluation spends its time.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from ..constants import LANG_DIM
from ..policies.base import OBS_LANG
from ..sim.env import RoboPenKitchenEnv
from ..sim.tasks import get_task
from .conditions import blocked_views, mask_views, perturb, perturb_step
from .plan import EpisodeSpec, condition_seed

#: Embedding lookup: instruction sentence -> (384,) float32.
LangFn = Callable[[str], np.ndarray]


def zero_lang(sentence: str) -> np.ndarray:
    """For policies that do not read the instruction (the stand-ins)."""
    return np.zeros(LANG_DIM, np.float32)


class TimedEnv:
    """An env whose camera renders are timed: ``render_s`` accumulates seconds spent rendering."""

    def __init__(self, env: RoboPenKitchenEnv):
        self.env = env
        self.render_s = 0.0
        renderer = env.renderer  # builds the GL context now, not inside the first timed step
        inner = renderer.render

        def timed_render(*args, **kwargs):
            t = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                self.render_s += time.perf_counter() - t

        renderer.render = timed_render

    def take_render_s(self) -> float:
        t, self.render_s = self.render_s, 0.0
        return t


def make_env(spec: EpisodeSpec, image_size: tuple[int, int], horizon: int | None,
             cameras: tuple[str, ...] | None = None) -> TimedEnv:
    """The episode's env, rendering ``cameras`` (None: all four)."""
    kwargs = {} if cameras is None else {"cameras": cameras}
    return TimedEnv(RoboPenKitchenEnv(spec.tasks[0], spec.level, image_size=image_size, horizon=horizon, **kwargs))


class _Episode:
    """The state of one running episode (shared by the serial and the lockstep loops)."""

    def __init__(self, tenv: TimedEnv, spec: EpisodeSpec, lang_of: LangFn, recorder=None):
        self.tenv, self.env, self.spec, self.lang_of = tenv, tenv.env, spec, lang_of
        self.recorder = recorder
        rng = np.random.default_rng(condition_seed(spec.seed, spec.condition))
        self.views = blocked_views(spec.condition, rng)
        self.perturb_at = perturb_step(rng) if spec.condition == "perturbed" else None
        self.perturb_rng = rng
        self.perturbation = ""
        self.t = dict(wall_s=0.0, reset_s=0.0, render_s=0.0, sim_s=0.0, policy_s=0.0)
        self.steps = 0            # over the whole episode (every task of an activity)
        self.task_index = 0
        self.completed = 0
        self.done = False
        self.success = False
        self.error = ""
        self._t0 = time.perf_counter()
        tenv.take_render_s()
        t = time.perf_counter()
        options = {"task": spec.tasks[0], "level": spec.level}
        if spec.kind == "activity":
            options["activity"] = spec.unit   # the activity's own start state
        self.obs, info = self.env.reset(seed=spec.seed, options=options)
        r = tenv.take_render_s()
        self.t["reset_s"] += time.perf_counter() - t - r
        self.t["render_s"] += r
        self.instruction = info["instruction"]
        self.lang = np.asarray(lang_of(self.instruction), np.float32)

    def policy_obs(self) -> dict[str, Any]:
        obs = mask_views(self.obs, self.views)
        obs[OBS_LANG] = self.lang
        if self.recorder is not None:
            self.recorder.add(obs, self.instruction, self.completed, len(self.spec.tasks))
        return obs

    def step(self, action: np.ndarray) -> bool:
        """Apply one action; returns True when the policy must be reset (next task started)."""
        if self.perturb_at is not None and self.steps == self.perturb_at:
            self.perturbation = perturb(self.env.world, self.env.task, self.perturb_rng)
        t = time.perf_counter()
        self.obs, _, terminated, truncated, _ = self.env.step(action)
        r = self.tenv.take_render_s()
        self.t["sim_s"] += time.perf_counter() - t - r
        self.t["render_s"] += r
        self.steps += 1
        if terminated:
            self.completed += 1
            if self.completed == len(self.spec.tasks):
                self.success = True
                self.finish()
                return False
            self.task_index += 1
            self.instruction = self.env.switch_task(self.spec.tasks[self.task_index])
            self.lang = np.asarray(self.lang_of(self.instruction), np.float32)
            return True
        if truncated:
            self.finish()
        return False

    def finish(self, error: str = "") -> None:
        self.done = True
        self.error = error
        self.t["wall_s"] = time.perf_counter() - self._t0
        if self.perturb_at is not None and not self.perturbation:
            self.perturbation = f"not reached: ended at step {self.steps}"
        if self.recorder is not None and not error:
            self.recorder.close(mask_views(self.obs, self.views), self.instruction, self.completed,
                                len(self.spec.tasks), self.success)

    def row(self) -> dict[str, Any]:
        s = self.spec
        if s.kind == "task":
            task = get_task(s.unit)
            names = dict(task=task.name, skill=task.skill, activity=";".join(task.activities))
        else:
            names = dict(task="", skill="", activity=s.unit)
        return dict(
            kind=s.kind, **names, level=s.level, condition=s.condition, episode=s.episode, seed=s.seed,
            success=int(self.success), steps=self.steps, tasks_completed=self.completed, n_tasks=len(s.tasks),
            blocked_views=";".join(self.views), perturbation=self.perturbation,
            **{k: round(v, 4) for k, v in self.t.items()},
        )


def _bind_and_reset(policy, env) -> None:
    if hasattr(policy, "bind_env"):
        policy.bind_env(env)
    policy.reset()


def run_episode(tenv: TimedEnv, policy, spec: EpisodeSpec, lang_of: LangFn, recorder=None) -> dict[str, Any]:
    """Roll out one episode with ``policy.act``; returns its result row (without method / run)."""
    ep = _Episode(tenv, spec, lang_of, recorder)
    _bind_and_reset(policy, tenv.env)
    while not ep.done:
        obs = ep.policy_obs()
        t = time.perf_counter()
        action = policy.act(obs)
        ep.t["policy_s"] += time.perf_counter() - t
        if ep.step(action):
            _bind_and_reset(policy, tenv.env)
    return ep.row()


def stack_obs(obs_list: Sequence[Mapping[str, Any]]) -> dict[str, np.ndarray]:
    return {k: np.stack([np.asarray(o[k]) for o in obs_list]) for k in obs_list[0]}


def run_lockstep(tenvs: Sequence[TimedEnv], policy, specs: Sequence[EpisodeSpec], lang_of: LangFn,
                 on_error: Callable[[EpisodeSpec, BaseException], None] | None = None) -> list[dict[str, Any]]:
    """Task episodes stepped in lockstep, one ``policy.act_batch`` call per step for all of them.

    An env whose episode has ended keeps sending its last observation (its actions are
    dropped) until every episode has ended: the policy's per-env state (action chunks) stays
    aligned with the batch. An exception in one env ends that episode only (``on_error``).
    Each episode's ``wall_s`` is its share of the batch's elapsed time.
    """
    if any(s.kind != "task" for s in specs):
        raise ValueError("lockstep batches hold task episodes only (an activity resets the policy mid-way)")
    t_batch = time.perf_counter()
    eps: list[_Episode | None] = []
    for tenv, spec in zip(tenvs, specs):
        try:
            eps.append(_Episode(tenv, spec, lang_of))
        except Exception as err:  # noqa: BLE001 -- reported with the episode, others go on
            eps.append(None)
            if on_error is None:
                raise
            on_error(spec, err)
    live = [e for e in eps if e is not None]
    if not live:
        return []
    policy.reset()
    frozen: list[dict[str, Any] | None] = [None] * len(live)  # last observation each env sent
    while not all(e.done for e in live):
        for i, e in enumerate(live):
            if not e.done:
                frozen[i] = e.policy_obs()
        t = time.perf_counter()
        actions = np.asarray(policy.act_batch(stack_obs(frozen)))
        dt = time.perf_counter() - t
        active = [i for i, e in enumerate(live) if not e.done]
        for i in active:
            e = live[i]
            e.t["policy_s"] += dt / len(active)
            try:
                e.step(actions[i])
            except Exception as err:  # noqa: BLE001
                e.finish(error=repr(err))
                if on_error is None:
                    raise
                on_error(e.spec, err)
    # The episodes ran side by side: each one's wall time is its share of the batch's time, so
    # that wall times (and the shares of time computed from them) add up over a run.
    share = (time.perf_counter() - t_batch) / len(live)
    for e in live:
        e.t["wall_s"] = share
    return [e.row() for e in live if not e.error]
def _unstack(batch: Mapping[str, np.ndarray]) -> list[dict[str, np.ndarray]]:
    n = len(next(iter(batch.values())))
    return [{k: v[i] for k, v in batch.items()} for i in range(n)]
