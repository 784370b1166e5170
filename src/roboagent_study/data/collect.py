"""Scripted demonstrations, written in the RoboSet layout (``roboagent-study collect``).

Work is split into *units*: one (task, scene) pair whose demonstrations go to one file, as one
recording session of the real dataset. Units run in worker processes (each keeps one world
and one renderer), a unit whose file exists is skipped (resume), and files appear only when
complete (``write_trials`` is atomic). Only successful demonstrations are kept; failures are
counted (in the file's ``collect_failed_attempts`` attribute) and replaced by further seeds.

The dataset folder holds only what its inputs determine: the files and ``collect_summary.json``
(the config, per-task kept / failed counts, files and bytes), the same bytes whether the folder
was written in one call or resumed. What a call took (wall time, demonstrations per minute, what
it wrote and skipped) goes to a timing file outside the data (``--timings``; the DVC stages use
``results/timings/<stage>.json``), so re-collecting never changes the data's hash.

Seeds: demonstration ``k`` of (task, scene) uses seed ``hash(task, scene, k)`` in [0, 1e6);
evaluation seeds start at 1e7, so the two never meet.
"""

from __future__ import annotations

import os
import time
import zlib
from dataclasses import asdict, dataclass, field
from pathlib import Path

import h5py
import numpy as np

from ..constants import CAMERAS, CONTROL_HZ, CTRL_ARM
from .files import write_json_atomic
from .roboset import (ATTR_ACTIVITY, ATTR_INSTRUCTION, ATTR_LEVEL, ATTR_SCENE, ATTR_SEED, ATTR_SKILL,
                      ATTR_TASK, ATTR_TRAJECTORY_ID, DATA_GROUP, TrialData, list_trials, trial_path, write_trials)

TRAIN_SEED_LIMIT = 1_000_000
#: Pick and Place get this many times more demonstrations than other skills, so that they make
#: up about 40% of the trajectories as in the paper's dataset.
PICK_PLACE_WEIGHT = 1.5
#: The dataset's record, in its folder: a function of the config alone (no timings).
SUMMARY_FILE = "collect_summary.json"
#: File attribute: the expert's failed attempts while the file's demonstrations were recorded.
ATTR_FAILED_ATTEMPTS = "collect_failed_attempts"
#: Config fields that do not change the data (left out of the summary).
_NEUTRAL_FIELDS = ("out", "workers")


@dataclass
class CollectConfig:
    """What ``collect`` generates.

    out: root folder of the dataset (``activity/Task_Name/scene_k/*.h5`` below it).
    tasks: task names and the registry's ``$name`` sets (``sim.task_sets``), e.g. ``["$train"]`` for
        every training task (the 38).
    demos_per_task: successful demonstrations per task (Pick / Place tasks get
        ``PICK_PLACE_WEIGHT`` times as many), spread evenly over ``scenes``.
    scenes: training scene indices (1..10) demonstrations are recorded in.
    image_size: (height, width) of every camera.
    depth: also record depth images (the RoboSet layout has them; they cost disk space).
    seed: base seed; changes every demonstration.
    workers: processes (0 = all cores).
    max_attempts: attempts per kept demonstration before a unit gives up.
    """

    out: str = "data/roboset_sim"
    tasks: list = field(default_factory=lambda: ["$train"])
    demos_per_task: int = 20
    scenes: list = field(default_factory=lambda: list(range(1, 11)))
    image_size: tuple = (72, 128)
    depth: bool = True
    seed: int = 0
    workers: int = 0
    max_attempts: int = 3

    def __post_init__(self):
        from ..params import expand_task_sets
        from ..sim.scenes import TRAIN_SCENES
        from ..sim.task_sets import builtin_task_sets
        from ..sim.tasks import TASKS

        tasks = [self.tasks] if isinstance(self.tasks, str) else list(self.tasks)
        self.tasks = expand_task_sets(tasks, None, builtin_task_sets(), where="collect.tasks")
        unknown = [t for t in self.tasks if t not in TASKS]
        if unknown:
            raise ValueError(f"unknown tasks {unknown} in collect.tasks; valid: {sorted(TASKS)} or a set: "
                             f"{sorted('$' + s for s in builtin_task_sets())}")
        held_out = [t for t in self.tasks if TASKS[t].split == "L4"]
        if held_out:
            raise ValueError(f"tasks {held_out} belong to the unseen L4 kitchen and are never in training data")
        if self.demos_per_task < 1:
            raise ValueError(f"demos_per_task must be >= 1, got {self.demos_per_task}")
        bad = [s for s in self.scenes if not 1 <= int(s) <= len(TRAIN_SCENES)]
        if bad or not self.scenes:
            raise ValueError(f"scenes must be training scene indices 1..{len(TRAIN_SCENES)}, got {self.scenes}")
        self.scenes = [int(s) for s in self.scenes]
        h, w = self.image_size
        if h < 16 or w < 16:
            raise ValueError(f"image_size must be at least 16x16, got {self.image_size}")
        self.image_size = (int(h), int(w))
        if self.workers < 0:
            raise ValueError(f"workers must be >= 0, got {self.workers}")
        if self.max_attempts < 1:
            raise ValueError(f"max_attempts must be >= 1, got {self.max_attempts}")


@dataclass(frozen=True)
class Unit:
    task: str
    scene: int
    n_demos: int
    path: str


def demos_for(task: str, cfg: CollectConfig) -> int:
    from ..sim.tasks import get_task

    weight = PICK_PLACE_WEIGHT if get_task(task).skill in ("Pick", "Place") else 1.0
    return max(1, int(round(cfg.demos_per_task * weight)))


def plan_units(cfg: CollectConfig) -> list[Unit]:
    """Every (task, scene) file to write, with how many demonstrations it holds."""
    from ..sim.tasks import get_task

    units = []
    for task in cfg.tasks:
        n = demos_for(task, cfg)
        per_scene = np.full(len(cfg.scenes), n // len(cfg.scenes))
        per_scene[: n % len(cfg.scenes)] += 1
        t = get_task(task)
        activity = t.activities[0] if t.activities else ("held_out" if t.split != "train" else "kitchen")
        for scene, k in zip(cfg.scenes, per_scene):
            if k == 0:
                continue
            path = trial_path(cfg.out, activity, task, scene, stamp=f"seed{cfg.seed}")
            units.append(Unit(task, scene, int(k), str(path)))
    return units


def demo_seed(task: str, scene: int, k: int, base: int) -> int:
    return zlib.crc32(f"{task}|{scene}|{k}|{base}".encode()) % TRAIN_SEED_LIMIT


def attempt_seeds(unit: Unit, base: int, max_attempts: int) -> list[int]:
    """The seeds a unit tries, in order, until ``unit.n_demos`` succeeded (the expert check
    replays them: ``roboagent-study expert-check --level train``)."""
    return [demo_seed(unit.task, unit.scene, k, base) for k in range(unit.n_demos * max_attempts)]


# --- worker side ------------------------------------------------------------------------------
_WORKER: dict = {}


def _worker_init(image_size, depth):
    os.environ.setdefault("MUJOCO_GL", "egl")
    import torch

    torch.set_num_threads(1)
    _WORKER.update(image_size=tuple(image_size), depth=depth)


def _renderer(world, image_size, depth):
    from ..sim.render import MultiCamRenderer

    key = (id(world), tuple(image_size), depth)
    if _WORKER.get("renderer_key") != key:
        _WORKER["renderer"] = MultiCamRenderer(world.model, *image_size, cameras=CAMERAS, depth=depth)
        _WORKER["renderer_key"] = key
    return _WORKER["renderer"]


def record_demo(world, task, scene_name: str, seed: int, image_size, depth: bool) -> TrialData | None:
    """One expert demonstration of ``task``; ``None`` if the expert failed."""
    from ..experts import make_expert
    from ..sim.levels import sample_episode

    rng = np.random.default_rng(seed)
    state = sample_episode(world, task, "train", rng, scene=scene_name)
    expert = make_expert(task, world, rng, state)
    renderer = _renderer(world, image_size, depth)
    frames = {c: [] for c in CAMERAS}
    depths = {c: [] for c in CAMERAS}
    rec = {k: [] for k in ("ctrl_arm", "ctrl_ee", "qp_arm", "qv_arm", "qp_ee", "qv_ee", "pose_ee")}
    success = False

    def log_obs():
        out = renderer.render(world.data)
        for c in CAMERAS:
            frames[c].append(out[c][0])
            if depth:
                depths[c].append(out[c][1])
        rec["qp_arm"].append(world.qp_arm)
        rec["qv_arm"].append(world.qv_arm)
        rec["qp_ee"].append(world.gripper_opening)
        rec["qv_ee"].append(world.gripper_velocity)
        rec["pose_ee"].append(np.concatenate([world.ee_pos, world.ee_quat]))

    for step in range(task.horizon + 25):
        log_obs()
        action = expert.act()
        rec["ctrl_arm"].append(action[:7])
        rec["ctrl_ee"].append(action[7:8])
        world.set_ctrl(action[:7], action[7])
        world.step()
        state["step"] = step + 1
        if task.update is not None:
            task.update(world, state)
        success = task.success(world, state)
        if expert.done:
            break
    if not success:
        return None
    # The real logger records one last observation whose action is NaN; so do we.
    log_obs()
    rec["ctrl_arm"].append(np.full(7, np.nan))
    rec["ctrl_ee"].append(np.full(1, np.nan))
    n = len(rec["qp_arm"])
    kw = {f"rgb_{c}": np.stack(frames[c]) for c in CAMERAS}
    if depth:
        kw.update({f"d_{c}": np.stack(depths[c]) for c in CAMERAS})
    return TrialData(
        ctrl_arm=np.stack(rec["ctrl_arm"]), ctrl_ee=np.stack(rec["ctrl_ee"]), qp_arm=np.stack(rec["qp_arm"]),
        qv_arm=np.stack(rec["qv_arm"]), qp_ee=np.array(rec["qp_ee"]), qv_ee=np.array(rec["qv_ee"]),
        time=np.arange(n) / CONTROL_HZ, pose_ee=np.stack(rec["pose_ee"]), solved=1.0,
        attrs={ATTR_SEED: int(seed), ATTR_TRAJECTORY_ID: f"{task.name}/scene_{state['scene'].split('_')[-1]}/{seed}"},
        **kw)


def run_unit(unit: Unit, base_seed: int, max_attempts: int) -> dict:
    from ..sim.scenes import TRAIN_SCENES
    from ..sim.tasks import get_task
    from ..sim.world import KitchenWorld

    t0 = time.time()
    if "world" not in _WORKER:
        _WORKER["world"] = KitchenWorld()
    world = _WORKER["world"]
    task = get_task(unit.task)
    scene = TRAIN_SCENES[unit.scene - 1]
    trials, failures = [], 0
    for seed in attempt_seeds(unit, base_seed, max_attempts):
        if len(trials) == unit.n_demos:
            break
        try:
            demo = record_demo(world, task, scene.name, seed, _WORKER["image_size"], _WORKER["depth"])
        except RuntimeError:   # an unreachable start state counts as a failed attempt
            demo = None
        if demo is None:
            failures += 1
        else:
            trials.append(demo)
    if trials:
        write_trials(unit.path, trials, {
            ATTR_TASK: task.name, ATTR_INSTRUCTION: task.instruction, ATTR_SKILL: task.skill,
            ATTR_ACTIVITY: task.activities[0] if task.activities else "", ATTR_SCENE: unit.scene,
            ATTR_LEVEL: "train", ATTR_FAILED_ATTEMPTS: int(failures)})
    steps = sum(t.num_steps for t in trials)
    return {"task": unit.task, "scene": unit.scene, "kept": len(trials), "failed": failures, "steps": steps,
            "seconds": time.time() - t0, "path": unit.path if trials else None}


def _run_unit_star(args):
    return run_unit(*args)


def collect(cfg: CollectConfig, progress: bool = True, timings: str | os.PathLike | None = None) -> dict:
    """Generate (or complete) the dataset. Writes ``collect_summary.json`` (``dataset_summary``)
    into ``cfg.out`` and, given ``timings``, this call's record (``call_record``) to that file;
    returns both merged."""
    from tqdm import tqdm

    units = plan_units(cfg)
    todo = [u for u in units if not Path(u.path).exists()]
    workers = cfg.workers or os.cpu_count() or 1
    t0 = time.time()
    results = []
    args = [(u, cfg.seed, cfg.max_attempts) for u in todo]
    bar = tqdm(total=len(todo), desc="collect", unit="file", disable=not progress)
    if workers == 1 or len(todo) <= 1:
        _worker_init(cfg.image_size, cfg.depth)
        for a in args:
            results.append(_run_unit_star(a))
            bar.update(1)
    else:
        import multiprocessing as mp

        ctx = mp.get_context("spawn")
        with ctx.Pool(workers, initializer=_worker_init, initargs=(cfg.image_size, cfg.depth)) as pool:
            for r in pool.imap_unordered(_run_unit_star, args):
                results.append(r)
                bar.update(1)
                bar.set_postfix(kept=sum(x["kept"] for x in results), failed=sum(x["failed"] for x in results))
    bar.close()
    wall = time.time() - t0
    summary = dataset_summary(cfg, units, results)
    write_json_atomic(Path(cfg.out) / SUMMARY_FILE, summary)
    record = call_record(units, todo, results, wall, workers=1 if workers == 1 or len(todo) <= 1 else workers)
    if timings is not None:
        write_json_atomic(timings, record)
    return {**summary, **record}


def dataset_summary(cfg: CollectConfig, units: list[Unit], results: list[dict]) -> dict:
    """The dataset's record, from its files (and this call's results for units that wrote none):
    the same whether the folder was written in one call or resumed over several.

    config: the settings that change the data. units: planned (task, scene) files; files / bytes:
    those on disk. demos_kept / demos_failed / steps: over the whole dataset. per_task: task ->
    {kept, failed}. A file written before failures were recorded counts 0 failed attempts.
    """
    ran = {(r["task"], r["scene"]): r for r in results}
    per_task: dict = {}
    files, size, steps = 0, 0, 0
    for u in units:
        path = Path(u.path)
        r = ran.get((u.task, u.scene))
        if path.is_file():
            kept, failed, n = _file_counts(path)
            files += 1
            size += path.stat().st_size
        elif r is not None:   # every attempt failed: no file (a later call tries the unit again)
            kept, failed, n = 0, r["failed"], 0
        else:
            continue
        d = per_task.setdefault(u.task, {"kept": 0, "failed": 0})
        d["kept"] += kept
        d["failed"] += failed
        steps += n
    config = {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(cfg).items()
              if k not in _NEUTRAL_FIELDS}
    return {"config": config, "units": len(units), "files": files, "bytes": size,
            "demos_kept": sum(d["kept"] for d in per_task.values()),
            "demos_failed": sum(d["failed"] for d in per_task.values()), "steps": steps,
            "per_task": per_task}


def call_record(units: list[Unit], todo: list[Unit], results: list[dict], wall: float, workers: int) -> dict:
    """What one ``collect`` call did and took (the timing file; never inside the data)."""
    kept = sum(r["kept"] for r in results)
    return {"units_written_now": sum(1 for r in results if r["path"]),
            "units_skipped_existing": len(units) - len(todo),
            "demos_kept_now": kept, "demos_failed_now": sum(r["failed"] for r in results),
            "steps_now": sum(r["steps"] for r in results), "wall_s_now": round(wall, 3),
            "demos_per_minute_now": round(kept / wall * 60, 3) if wall > 0 and kept else None,
            "workers": workers}


def _file_counts(path: Path) -> tuple[int, int, int]:
    """(demonstrations, failed attempts, steps) of one collected file."""
    with h5py.File(path, "r") as f:
        trials = list_trials(f)
        steps = sum(int(f[t][DATA_GROUP][CTRL_ARM].shape[0]) for t in trials)
        return len(trials), int(f.attrs.get(ATTR_FAILED_ATTEMPTS, 0)), steps
