"""Running the scripted experts without a camera: per-task success and whole activities.

Experts read simulator state, not images, so these checks render nothing and run at physics
speed (``roboagent-study expert-check``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from ..sim.levels import check_level, sample_episode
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


def run_task(world: KitchenWorld, task, state: dict, rng, max_steps: int) -> tuple[bool, int]:
    """Let the expert act from the current state until it succeeds (and its plan ends)."""
    expert = make_expert(task, world, rng, state)
    success = False
    steps = 0
    for steps in range(1, max_steps + 1):
        action = expert.act()
        world.set_ctrl(action[:7], action[7])
        world.step()
        state["step"] = steps
        if task.update is not None:
            task.update(world, state)
        success = success or task.success(world, state)
        if expert.done:
            break
    return bool(task.success(world, state) or success), steps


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


_WORLD: dict = {}


def _run_job(job: _Job) -> dict:
    world = _WORLD.setdefault("w", KitchenWorld())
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
