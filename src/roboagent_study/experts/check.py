"""Running the scripted experts without a camera: per-task success and whole activities.

Experts read simulator state, not images, so these checks render nothing and run at physics
speed (``roboagent-study expert-check``). Two kinds of check:

- at a level (L1, L2, ...): ``expert_check`` samples starts of that level, and a task counts as
  solved if its predicate held at any step (as an evaluation episode ends at its first success);
- on the training data's distribution: ``collect_check`` replays the very attempts ``collect``
  makes (its (task, scene, seed) sessions, ``Session``), judged as collect keeps a
  demonstration: by the predicate at the step the expert's plan ended (``collect_attempt``).
  Rendering changes no physics, so the replay reproduces collect's kept / failed per task.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from ..sim.levels import check_level, sample_episode
from ..sim.scenes import TRAIN_SCENES
from ..sim.starts import record_start
from ..sim.tasks import ACTIVITIES, TASKS, get_task
from ..sim.world import KitchenWorld
from . import make_expert

#: Extra steps an expert may take beyond the task's horizon before it is called a failure.
EXPERT_SLACK = 25


def level_for(task_name: str, level: str) -> str:
    """The requested level, or the held-out task's own level (L3 / L4) where it must be that."""
    split = get_task(task_name).split
    if split == "L3":
        return "L3"
    if split == "L4":
        return "L4"
    if level == "L3" and split == "plasticity":   # the new task has its own L3 variant
        return "L3"
    if level in ("L3", "L4"):
        return "L1"
    return level


def play_expert(world: KitchenWorld, task, state: dict, rng, max_steps: int) -> tuple[bool, bool, int]:
    """Let the expert act from the current state until its plan ends (or ``max_steps``).

    Returns (solved at some step, solved at the last step, steps). The loop is collect's
    (``data.collect.record_demo``) without the camera.
    """
    expert = make_expert(task, world, rng, state)
    ever = final = False
    steps = 0
    for steps in range(1, max_steps + 1):
        action = expert.act()
        world.set_ctrl(action[:7], action[7])
        world.step()
        state["step"] = steps
        if task.update is not None:
            task.update(world, state)
        final = bool(task.success(world, state))
        ever = ever or final
        if expert.done:
            break
    return ever, final, steps


def run_task(world: KitchenWorld, task, state: dict, rng, max_steps: int) -> tuple[bool, int]:
    """Let the expert act from the current state until its plan ends: (solved at some step, steps)."""
    ever, _, steps = play_expert(world, task, state, rng, max_steps)
    return ever, steps


def expert_episode(task_name: str, level: str, seed: int, world: KitchenWorld | None = None) -> dict:
    task = get_task(task_name)
    check_level(task, level)
    world = world or KitchenWorld()
    rng = np.random.default_rng(seed)
    try:
        state = sample_episode(world, task, level, rng)
        ok, steps = run_task(world, task, state, rng, task.horizon + EXPERT_SLACK)
    except RuntimeError as err:   # an unreachable sampled start counts as a failure
        return {"task": task_name, "level": level, "seed": seed, "success": False, "steps": 0, "error": str(err)}
    return {"task": task_name, "level": level, "seed": seed, "success": ok, "steps": steps}


def collect_attempt(task_name: str, scene: int, seed: int, world: KitchenWorld | None = None) -> dict:
    """One attempt of ``collect`` at a demonstration, without the camera: the training level's
    start of ``task_name`` in training scene ``scene`` (1..10) from ``seed``; a success is the
    predicate holding at the step the expert's plan ended, the demonstration collect keeps."""
    task = get_task(task_name)
    world = world or KitchenWorld()
    rng = np.random.default_rng(seed)
    row = {"task": task_name, "scene": int(scene), "seed": int(seed)}
    try:
        state = sample_episode(world, task, "train", rng, scene=TRAIN_SCENES[scene - 1].name)
        ever, final, steps = play_expert(world, task, state, rng, task.horizon + EXPERT_SLACK)
    except RuntimeError as err:   # an unreachable start: collect counts a failed attempt
        return {**row, "success": False, "solved_before_end": False, "steps": 0, "error": str(err)}
    return {**row, "success": final, "solved_before_end": ever and not final, "steps": steps}


def activity_episode(activity: str, seed: int, level: str = "L1", world: KitchenWorld | None = None) -> dict:
    """Play a whole activity with the experts: each task starts where the previous one ended."""
    if activity not in ACTIVITIES:
        raise ValueError(f"unknown activity {activity!r}; valid: {sorted(ACTIVITIES)}")
    world = world or KitchenWorld()
    rng = np.random.default_rng(seed)
    names = ACTIVITIES[activity]
    state = sample_episode(world, get_task(names[0]), level, rng, activity=activity)
    done = 0
    for i, name in enumerate(names):
        task = get_task(name)
        if i:   # the next task starts where this one left the kitchen
            state = record_start(world, {"step": 0})
        ok, _ = run_task(world, task, state, rng, task.horizon + EXPERT_SLACK)
        if not ok:
            break
        done += 1
    return {"activity": activity, "seed": seed, "tasks_completed": done, "tasks": len(names),
            "success": done == len(names)}


@dataclass(frozen=True)
class _Job:
    kind: str
    name: str
    level: str
    seed: int


@dataclass(frozen=True)
class Session:
    """One (task, scene) recording session of ``collect`` (its ``Unit``): ``seeds`` are tried in
    order until ``n_demos`` succeeded (``data.collect.attempt_seeds`` lists them)."""

    task: str
    scene: int
    n_demos: int
    seeds: tuple[int, ...]


_WORLD: dict = {}


def _run_job(job) -> dict | list[dict]:
    world = _WORLD.setdefault("w", KitchenWorld())
    if isinstance(job, Session):   # collect's loop: stop at the n_demos-th success
        rows = []
        for seed in job.seeds:
            if sum(r["success"] for r in rows) == job.n_demos:
                break
            rows.append(collect_attempt(job.task, job.scene, seed, world))
        return rows
    if job.kind == "task":
        return expert_episode(job.name, job.level, job.seed, world)
    return activity_episode(job.name, job.seed, job.level, world)


def _map(jobs: list[_Job], workers: int, progress: bool, desc: str) -> list[dict]:
    from tqdm import tqdm

    workers = workers or os.cpu_count() or 1
    if workers == 1:
        return [_run_job(j) for j in tqdm(jobs, desc=desc, disable=not progress)]
    import multiprocessing as mp

    with mp.get_context("spawn").Pool(workers) as pool:
        return list(tqdm(pool.imap(_run_job, jobs, chunksize=4), total=len(jobs), desc=desc, disable=not progress))


def expert_check(tasks=None, level: str = "L1", episodes: int = 50, seed: int = 0, workers: int = 0,
                 progress: bool = True) -> list[dict]:
    """Per-task expert success: a list of {task, level, episodes, successes}."""
    names = list(tasks) if tasks else list(TASKS)
    for n in names:
        get_task(n)
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    jobs = [_Job("task", n, level_for(n, level), seed + k) for n in names for k in range(episodes)]
    rows = _map(jobs, workers, progress, "expert-check")
    table = []
    for n in names:
        mine = [r for r in rows if r["task"] == n]
        table.append({"task": n, "level": mine[0]["level"], "episodes": len(mine),
                      "successes": sum(r["success"] for r in mine),
                      "failed_seeds": [r["seed"] for r in mine if not r["success"]]})
    return table


def sample_sessions(sessions: list[Session], per_task: int) -> list[Session]:
    """At most ``per_task`` of collect's attempts of each task, each run whatever the others did.

    Only the attempts collect makes whatever happens are drawn (the first ``n_demos`` seeds of
    each session; a replacement seed runs only after a failure), taken in turn from each scene
    (every scene's first seed, then every scene's second, ...).
    """
    if per_task < 1:
        raise ValueError(f"sample must be >= 1 attempts per task, got {per_task}")
    out = []
    for task in dict.fromkeys(s.task for s in sessions):
        mine = [s for s in sessions if s.task == task]
        order = [(i, k) for k in range(max(s.n_demos for s in mine)) for i, s in enumerate(mine) if k < s.n_demos]
        chosen = order[:per_task]
        for i, s in enumerate(mine):
            seeds = tuple(s.seeds[k] for j, k in chosen if j == i)
            if seeds:
                out.append(Session(s.task, s.scene, len(seeds), seeds))
    return out


def collect_check(sessions: list[Session], sample: int | None = None, workers: int = 0,
                  progress: bool = True) -> list[dict]:
    """The experts on the training data's own attempts: per task {task, level, attempts,
    successes, failed, failure_rate, failed_attempts: [(scene, seed)], solved_before_end}.

    ``sessions``: collect's, in its order. Without ``sample`` every session is replayed as
    collect runs it (attempts, successes and failures are collect's own ``per_task`` counts);
    with ``sample``, at most that many attempts per task (``sample_sessions``).
    ``solved_before_end``: failed attempts whose predicate held at an earlier step (an object
    set down, then disturbed before the plan ended).
    """
    if sample is not None:
        sessions = sample_sessions(sessions, sample)
    rows = [r for part in _map(list(sessions), workers, progress, "expert-check (collect)") for r in part]
    table = []
    for task in dict.fromkeys(s.task for s in sessions):
        mine = [r for r in rows if r["task"] == task]
        ok = sum(r["success"] for r in mine)
        table.append({"task": task, "level": "train", "attempts": len(mine), "successes": ok,
                      "failed": len(mine) - ok, "failure_rate": (len(mine) - ok) / len(mine),
                      "failed_attempts": [(r["scene"], r["seed"]) for r in mine if not r["success"]],
                      "solved_before_end": sum(r["solved_before_end"] for r in mine)})
    return table


def activity_check(activities=None, level: str = "L1", episodes: int = 50, seed: int = 0, workers: int = 0,
                   progress: bool = True) -> list[dict]:
    names = list(activities) if activities else list(ACTIVITIES)
    jobs = [_Job("activity", a, level, seed + k) for a in names for k in range(episodes)]
    rows = _map(jobs, workers, progress, "activities")
    out = []
    for a in names:
        mine = [r for r in rows if r["activity"] == a]
        out.append({"activity": a, "level": level, "episodes": len(mine),
                    "successes": sum(r["success"] for r in mine),
                    "mean_tasks_completed": float(np.mean([r["tasks_completed"] for r in mine])),
                    "failed_seeds": [r["seed"] for r in mine if not r["success"]]})
    return out
