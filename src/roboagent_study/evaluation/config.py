"""What one evaluation run does: levels, tasks, activities, conditions, episodes, parallelism.

``EvalConfig`` is built by the CLI (``roboagent-study evaluate``, the eval stages) and the
tests alike, from the ``evaluation`` section of
``params.yaml`` when there is one (``EvalConfig.from_params``) and command-line overrides.
Every field is checked on construction, so bad input fails before any rollout starts.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..constants import CAMERAS
from ..params import expand_task_sets
from ..sim.levels import check_level
from ..sim.task_sets import builtin_task_sets
from ..sim.tasks import ACTIVITIES, TASKS, get_task, tasks_in_split

#: Robustness conditions (paper, "Robustness analysis"): blocked camera views, active perturbation.
CONDITIONS = ("none", "blocked_1", "blocked_2", "blocked_3", "perturbed")
#: Levels an evaluation may use (``train`` is the training distribution, for sanity checks).
EVAL_LEVELS = ("train", "L1", "L2", "L3", "L4")
#: Levels whose tasks are the training tasks, hence the only ones where activities run.
ACTIVITY_LEVELS = ("train", "L1", "L2")
#: Paper: every per-task percentage is a multiple of 10 (``paper_numbers.yaml``: trials_per_task).
DEFAULT_EPISODES = 10


def level_tasks(level: str) -> list[str]:
    """The tasks a level evaluates, exactly as the task registry declares them.

    train, L1, L2: the training tasks; L3: the held-out tasks (split ``L3``; the plasticity task
    is allowed at L3 too but only when named); L4: the unseen kitchen's ``l4_*`` tasks.
    """
    if level not in EVAL_LEVELS:
        raise ValueError(f"unknown level {level!r}; valid levels: {list(EVAL_LEVELS)}")
    split = {"train": "train", "L1": "train", "L2": "train", "L3": "L3", "L4": "L4"}[level]
    return tasks_in_split(split)


@dataclass
class EvalConfig:
    """One evaluation run.

    levels: generalization levels to evaluate (``L1``..``L4``; ``train`` for sanity checks).
    episodes: episodes per task and level: an int for every level, or ``{level: int}``.
    tasks: task names to evaluate (None: every task of each level, per ``level_tasks``). A named
        task is evaluated at each requested level where the registry allows it; a task allowed at
        none of them is an error. The registry's task sets expand in place (``expand_tasks``):
        ``$activities`` (every task of the 6 activities), ``$<activity>`` (e.g. ``$heat_soup``),
        ``$train`` / ``$L3`` / ``$L4`` (a split's tasks); params.yaml's ``task_sets`` are expanded
        before, by ``evaluate --from-params``.
    tasks_by_level: ``{level: task names}`` replacing ``tasks`` at those levels (sets expand
        the same way), e.g. ``{L2: [$activities]}`` to run L2 on the activities' tasks only.
    activities: activity names to evaluate as whole activities (``"all"`` for every one; empty:
        none). They run at the levels in ``ACTIVITY_LEVELS`` only (their tasks are training tasks).
    activity_episodes: episodes per activity and level (None: same as ``episodes``).
    conditions: robustness conditions from ``CONDITIONS``; every task episode is run under each.
    image_size: (height, width) of every camera (None: the policy's ``image_hw``, else the env's
        default). Must match what the policy was trained on.
    cameras: the cameras rendered (None: all four, what a policy sees). ``()`` renders none,
        for the stand-ins, which do not look at the images (the task audit): a step is then
        physics only, about 3x faster. Videos and blocked-camera conditions need all four.
    horizon: steps per task before truncation (None: each task's own horizon). Short horizons
        are for tests and smoke runs only.
    workers: rollout processes (0: all cores; 1: in this process, no subprocess at all).
    envs_per_worker: environments stepped in lockstep per policy call (batched inference via
        ``act_batch``); used only for policies that have ``act_batch`` and for task episodes.
    device: torch device for the policy (``cpu``, ``cuda``, ``auto`` = cuda when available).
    torch_threads: intra-op threads per worker (1 keeps workers from fighting over cores).
    videos_per_level: episodes per level recorded as MP4 + GIF (condition ``none`` first).
    video_scale: integer up-scaling of the camera images in videos (text needs the room).
    resume: keep rows already in ``episodes.csv`` and evaluate only what is missing.
    """

    levels: tuple[str, ...] = ("L1",)
    episodes: int | Mapping[str, int] = DEFAULT_EPISODES
    tasks: tuple[str, ...] | None = None
    tasks_by_level: Mapping[str, Sequence[str]] | None = None
    activities: tuple[str, ...] = ()
    activity_episodes: int | None = None
    conditions: tuple[str, ...] = ("none",)
    image_size: tuple[int, int] | None = None
    cameras: tuple[str, ...] | None = None
    horizon: int | None = None
    workers: int = 0
    envs_per_worker: int = 1
    device: str = "cpu"
    torch_threads: int = 1
    videos_per_level: int = 2
    video_scale: int = 2
    resume: bool = True

    def __post_init__(self) -> None:
        self.levels = _as_tuple(self.levels, "levels")
        self.conditions = _as_tuple(self.conditions, "conditions")
        self.tasks = None if self.tasks is None else expand_tasks(_as_tuple(self.tasks, "tasks"), "tasks")
        if self.tasks_by_level is not None:
            if not isinstance(self.tasks_by_level, Mapping):
                raise ValueError(f"tasks_by_level must map levels to task lists, got {self.tasks_by_level!r}")
            bad = sorted(set(self.tasks_by_level) - set(EVAL_LEVELS))
            if bad:  # (levels not evaluated this time are allowed: one spec serves every scale)
                raise ValueError(f"tasks_by_level names unknown level(s) {bad}; valid levels: {list(EVAL_LEVELS)}")
            self.tasks_by_level = {str(lv): expand_tasks(_as_tuple(names, f"tasks_by_level[{lv}]"),
                                                         f"tasks_by_level[{lv}]")
                                   for lv, names in self.tasks_by_level.items()}
            for lv, names in self.tasks_by_level.items():
                bad = [t for t in names if t not in TASKS]
                if bad:
                    raise ValueError(f"unknown task(s) {bad} in tasks_by_level[{lv}]; valid tasks: {sorted(TASKS)}")
        if isinstance(self.activities, str):
            self.activities = (self.activities,)
        self.activities = tuple(self.activities or ())
        if self.activities == ("all",):
            self.activities = tuple(ACTIVITIES)
        if not self.levels:
            raise ValueError("levels must name at least one level")
        bad = [lv for lv in self.levels if lv not in EVAL_LEVELS]
        if bad:
            raise ValueError(f"unknown level(s) {bad}; valid levels: {list(EVAL_LEVELS)}")
        if len(set(self.levels)) != len(self.levels):
            raise ValueError(f"levels repeat: {list(self.levels)}")
        bad = [c for c in self.conditions if c not in CONDITIONS]
        if bad or not self.conditions:
            raise ValueError(f"unknown condition(s) {bad or '(none given)'}; valid conditions: {list(CONDITIONS)}")
        if isinstance(self.episodes, Mapping):
            self.episodes = {str(k): v for k, v in self.episodes.items()}
            missing = [lv for lv in self.levels if lv not in self.episodes]
            if missing:
                raise ValueError(f"episodes gives no count for level(s) {missing} (has {sorted(self.episodes)})")
        for lv in self.levels:
            n = self.episodes_at(lv)
            if not isinstance(n, int) or isinstance(n, bool) or n < 1:
                raise ValueError(f"episodes per task must be a positive int, got {n!r} at level {lv}")
        if self.activity_episodes is not None and (not isinstance(self.activity_episodes, int)
                                                   or self.activity_episodes < 1):
            raise ValueError(f"activity_episodes must be a positive int or None, got {self.activity_episodes!r}")
        bad = [a for a in self.activities if a not in ACTIVITIES]
        if bad:
            raise ValueError(f"unknown activit(y/ies) {bad}; valid: {sorted(ACTIVITIES)} or 'all'")
        if self.tasks is not None:
            bad = [t for t in self.tasks if t not in TASKS]
            if bad:
                raise ValueError(f"unknown task(s) {bad}; valid tasks: {sorted(TASKS)}")
            for t in self.tasks:
                if not any(allowed_at(t, lv) for lv in self.levels):
                    raise ValueError(f"task {t!r} ({get_task(t).split} split) cannot be evaluated at "
                                     f"level(s) {list(self.levels)}")
        if self.activities and not any(lv in ACTIVITY_LEVELS for lv in self.levels):
            raise ValueError(f"activities run at levels {list(ACTIVITY_LEVELS)} only (their tasks are "
                             f"training tasks); requested levels: {list(self.levels)}")
        if not self.tasks_at_any_level() and not self.activities:
            raise ValueError("nothing to evaluate: no task at the requested levels and no activity")
        if self.image_size is not None:
            hw = tuple(int(v) for v in self.image_size)
            if len(hw) != 2 or min(hw) < 8:
                raise ValueError(f"image_size must be (height, width), each >= 8, got {self.image_size!r}")
            self.image_size = hw
        if self.cameras is not None:
            self.cameras = _as_tuple(self.cameras, "cameras") if self.cameras else ()
            bad = [c for c in self.cameras if c not in CAMERAS]
            if bad:
                raise ValueError(f"unknown camera(s) {bad}; valid cameras: {list(CAMERAS)}")
            if set(self.cameras) != set(CAMERAS):
                blocked = [c for c in self.conditions if c.startswith("blocked")]
                if blocked or self.videos_per_level:
                    raise ValueError(f"cameras {list(self.cameras)} render fewer than all four "
                                     f"{list(CAMERAS)}: conditions {blocked} and videos "
                                     f"(videos_per_level={self.videos_per_level}) need them all")
        if self.horizon is not None and (not isinstance(self.horizon, int) or self.horizon < 1):
            raise ValueError(f"horizon must be a positive int or None, got {self.horizon!r}")
        if not isinstance(self.workers, int) or self.workers < 0:
            raise ValueError(f"workers must be >= 0 (0 = all cores), got {self.workers!r}")
        if not isinstance(self.envs_per_worker, int) or self.envs_per_worker < 1:
            raise ValueError(f"envs_per_worker must be >= 1, got {self.envs_per_worker!r}")
        if self.torch_threads < 1:
            raise ValueError(f"torch_threads must be >= 1, got {self.torch_threads}")
        if self.videos_per_level < 0 or self.video_scale < 1:
            raise ValueError(f"videos_per_level must be >= 0 and video_scale >= 1, got "
                             f"{self.videos_per_level}, {self.video_scale}")

    # ------------------------------------------------------------------------------------
    def episodes_at(self, level: str) -> int:
        return self.episodes[level] if isinstance(self.episodes, Mapping) else self.episodes

    def tasks_at(self, level: str) -> list[str]:
        """Tasks evaluated at ``level`` (registry order)."""
        if self.tasks_by_level and level in self.tasks_by_level:
            return [t for t in self.tasks_by_level[level] if allowed_at(t, level)]
        if self.tasks is None:
            return level_tasks(level)
        return [t for t in self.tasks if allowed_at(t, level)]

    def tasks_at_any_level(self) -> bool:
        return any(self.tasks_at(lv) for lv in self.levels)

    def activities_at(self, level: str) -> list[str]:
        return list(self.activities) if level in ACTIVITY_LEVELS else []

    def n_workers(self) -> int:
        return self.workers or len(os.sched_getaffinity(0))

    @classmethod
    def from_params(cls, params: Mapping[str, Any] | str | os.PathLike | None = None,
                    **overrides: Any) -> "EvalConfig":
        """From the ``evaluation`` section of a params dict or ``params.yaml`` (a missing file or
        section gives the defaults), then ``overrides`` (None values are ignored)."""
        section: dict = {}
        if isinstance(params, (str, os.PathLike)):
            path = Path(params)
            if path.is_file():
                from ..params import load_params  # the active scale's profile applies

                section = dict(load_params(path).get("evaluation") or {})
        elif params is not None:
            section = dict(params.get("evaluation", params))
        valid = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(section) - valid)
        if unknown:
            raise ValueError(f"unknown evaluation option(s) {unknown}; valid options: {sorted(valid)}")
        section.update({k: v for k, v in overrides.items() if v is not None})
        return cls(**section)

    def to_dict(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in out.items()}


def allowed_at(task: str, level: str) -> bool:
    """Whether ``task`` can be evaluated at ``level`` (the registry's splits)."""
    try:
        check_level(get_task(task), level)
    except ValueError:
        return False
    return True


def expand_tasks(names: Sequence[str] | str | None, where: str = "tasks",
                 task_sets: Mapping[str, Sequence[str]] | None = None) -> tuple[str, ...] | None:
    """Task names with every ``$name`` set expanded in place, first occurrence kept: the
    registry's sets (``sim.task_sets``) and ``task_sets`` (params.yaml's, where given). A single
    task name is a list of one; ``where`` names the setting in errors (``params.expand_task_sets``)."""
    out = expand_task_sets(names if names is None or isinstance(names, str) else list(names),
                           dict(task_sets or {}), builtin_task_sets(), where)
    return None if out is None else (out,) if isinstance(out, str) else tuple(out)


def _as_tuple(value: Sequence[str] | str, what: str) -> tuple[str, ...]:
    if isinstance(value, str):
        return (value,)
    try:
        return tuple(value)
    except TypeError:
        raise ValueError(f"{what} must be a name or a list of names, got {value!r}") from None


__all__ = ["ACTIVITY_LEVELS", "CONDITIONS", "DEFAULT_EPISODES", "EVAL_LEVELS", "EvalConfig", "expand_tasks",
           "level_tasks"]
