"""The task audit: does each task need the policy, and can it be done?

Three stand-ins (``stand_ins``) are rolled out on every task at every level the task is valid
for (``sim.levels.check_level``):

``hold``    keeps the arm still: a success means the start state already satisfies the task.
``random``  wanders at random: a success rate of 5% or more means chance solves the task.
``expert``  the scripted expert: the task can be done from that start, at that level.

The episodes go through the evaluation harness (``runner.evaluate``), so they have the same
seeds, rows and resume as any evaluation: rows in ``<out>/<method>/episodes.csv``, the
per-task-and-level table in ``<out>/audit.csv`` (``audit_table``). ``analysis.protocol`` turns
the table into the report's Markdown.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from ..sim.tasks import TASKS, get_task
from .config import EVAL_LEVELS, EvalConfig, allowed_at, expand_tasks
from .metrics import task_table
from .policy_loader import PolicySpec
from .stand_ins import STAND_INS

AUDIT_METHODS = ("hold", "random", "expert")
#: Episodes per task and level of each stand-in (small: the audit covers ~125 task-levels).
DEFAULT_EPISODES = {"hold": 2, "random": 10, "expert": 5}
#: What each stand-in may score on a task that needs the policy (issue 17): hold never, random
#: on under 5% of the episodes.
MAX_RATE = {"hold": 0.0, "random": 0.05}
AUDIT_CSV = "audit.csv"


@dataclass
class AuditConfig:
    """One task audit.

    methods: stand-ins to roll out, from ``AUDIT_METHODS``.
    levels: levels audited; every task runs at each of them it is valid for.
    episodes: episodes per task and level: ``{method: int}`` (missing methods take
        ``DEFAULT_EPISODES``) or one int for every method.
    skill_episodes: ``{method: {skill: int}}``, episodes per task of those skills instead, e.g.
        ``{"random": {"Place": 20}}`` where chance could succeed (letting go anywhere, shoving a
        drawer): "under 5%" needs about 20 episodes. Their rows go to ``<method>_<n>/``.
    tasks: task names and the registry's ``$sets`` (None: every task of the registry).
    cameras: the cameras rendered: none by default, since no stand-in looks at the images (a
        step is then physics only, about 3x faster than four small views).
    image_size: camera (height, width) when ``cameras`` names any.
    horizon: steps per task (None: each task's own; shorter only for tests).
    workers: rollout processes (0: all cores; 1: in this process).
    run: the label of the rows' ``run`` column.
    """

    methods: tuple[str, ...] = AUDIT_METHODS
    levels: tuple[str, ...] = EVAL_LEVELS
    episodes: int | Mapping[str, int] = field(default_factory=lambda: dict(DEFAULT_EPISODES))
    skill_episodes: Mapping[str, Mapping[str, int]] = field(default_factory=dict)
    tasks: tuple[str, ...] | None = None
    cameras: tuple[str, ...] = ()
    image_size: tuple[int, int] = (24, 32)
    horizon: int | None = None
    workers: int = 1
    run: str = "audit"

    def __post_init__(self) -> None:
        self.methods = tuple(self.methods)
        self.levels = tuple(self.levels)
        if not self.methods:
            raise ValueError(f"methods is empty; choose from {list(AUDIT_METHODS)}")
        bad = [m for m in self.methods if m not in AUDIT_METHODS or m not in STAND_INS]
        if bad:
            raise ValueError(f"unknown audit method(s) {bad}; valid: {list(AUDIT_METHODS)}")
        if isinstance(self.episodes, Mapping):
            bad = sorted(set(self.episodes) - set(AUDIT_METHODS))
            if bad:
                raise ValueError(f"episodes names unknown method(s) {bad}; valid: {list(AUDIT_METHODS)}")
            self.episodes = {**DEFAULT_EPISODES, **dict(self.episodes)}
        for m in self.methods:
            n = self.episodes_of(m)
            if isinstance(n, bool) or not isinstance(n, int) or n < 1:
                raise ValueError(f"episodes of {m!r} must be a positive int, got {n!r}")
        self.skill_episodes = {str(m): dict(by_skill or {}) for m, by_skill in dict(self.skill_episodes or {}).items()}
        bad = sorted(set(self.skill_episodes) - set(AUDIT_METHODS))
        if bad:
            raise ValueError(f"skill_episodes names unknown method(s) {bad}; valid: {list(AUDIT_METHODS)}")
        skills = sorted({get_task(t).skill for t in TASKS})
        for m, by_skill in self.skill_episodes.items():
            bad = sorted(set(by_skill) - set(skills))
            if bad:
                raise ValueError(f"skill_episodes[{m!r}] names unknown skill(s) {bad}; valid: {skills}")
            for skill, n in by_skill.items():
                if isinstance(n, bool) or not isinstance(n, int) or n < 1:
                    raise ValueError(f"skill_episodes[{m!r}][{skill!r}] must be a positive int, got {n!r}")
        if self.tasks is not None:
            self.tasks = expand_tasks(self.tasks, "audit tasks")  # the registry's sets: $L3, $heat_soup, ...
            bad = [t for t in self.tasks if t not in TASKS]
            if bad:
                raise ValueError(f"unknown task(s) {bad}; valid tasks: {sorted(TASKS)}")
        self.eval_config(self.methods[0])  # the harness checks levels, tasks, sizes now

    def episodes_of(self, method: str) -> int:
        return self.episodes[method] if isinstance(self.episodes, Mapping) else self.episodes

    def task_groups(self, method: str) -> dict[int, tuple[str, ...]]:
        """``{episodes: tasks}`` of one stand-in: its count, and ``skill_episodes``' for those skills."""
        by_skill = self.skill_episodes.get(method, {})
        groups: dict[int, list[str]] = {}
        for t in self.tasks if self.tasks is not None else tuple(TASKS):
            groups.setdefault(by_skill.get(get_task(t).skill, self.episodes_of(method)), []).append(t)
        return {n: tuple(ts) for n, ts in groups.items()}

    def eval_config(self, method: str, episodes: int | None = None,
                    tasks: tuple[str, ...] | None = None) -> EvalConfig:
        """The harness's settings for one stand-in's part of the audit (its tasks with ``episodes``
        episodes each: by default its count and every task)."""
        tasks = tasks if tasks is not None else self.tasks if self.tasks is not None else tuple(TASKS)
        return EvalConfig(levels=self.levels, episodes=episodes or self.episodes_of(method), tasks=tasks,
                          image_size=self.image_size, cameras=tuple(self.cameras), horizon=self.horizon,
                          workers=self.workers, videos_per_level=0)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def audit_table(rows) -> pd.DataFrame:
    """One row per (task, level): each stand-in's episodes, successes and rate, and whether the
    task passes (``hold_ok``: hold never succeeds; ``random_ok``: random under 5%).

    Columns: task, skill, level, then ``<method>_n``, ``<method>_successes``, ``<method>_rate``
    for each method present, then ``hold_ok`` / ``random_ok`` where those methods are present.
    """
    t = task_table(rows, by=("method", "level", "condition"))
    t = t[t["condition"] == "none"]
    keys = ["task", "skill", "level"]
    if t.empty:
        return pd.DataFrame(columns=keys)
    out = None
    methods = [m for m in AUDIT_METHODS if m in set(t["method"])]
    for m in methods:
        part = t[t["method"] == m][[*keys, "n", "successes", "success_rate"]]
        part = part.rename(columns={"n": f"{m}_n", "successes": f"{m}_successes", "success_rate": f"{m}_rate"})
        out = part if out is None else out.merge(part, on=keys, how="outer")
    for m, limit in MAX_RATE.items():
        if m in methods:
            rate = out[f"{m}_rate"]
            out[f"{m}_ok"] = rate.isna() | ((rate <= limit) if limit == 0.0 else (rate < limit))
    level_order = {lv: i for i, lv in enumerate(EVAL_LEVELS)}
    task_order = {t: i for i, t in enumerate(TASKS)}
    out = out.assign(_l=out["level"].map(level_order), _t=out["task"].map(task_order))
    return out.sort_values(["_l", "_t"]).drop(columns=["_l", "_t"]).reset_index(drop=True)


def failing(table: pd.DataFrame) -> pd.DataFrame:
    """The (task, level) rows where a stand-in scores more than the task allows."""
    checks = [c for c in ("hold_ok", "random_ok") if c in table]
    if not checks:
        return table.iloc[:0]
    return table[~table[checks].all(axis=1)]


def run_audit(config: AuditConfig, out_dir: str | os.PathLike, *, table_path: str | os.PathLike | None = None,
              progress: bool = False, log: Callable[[str], None] | None = None,
              timings_dir: str | os.PathLike | None = None) -> pd.DataFrame:
    """Roll out ``config``'s stand-ins (resuming what ``out_dir`` holds); writes the table to
    ``table_path`` (default ``out_dir/audit.csv``) and returns it. Each folder's times go to
    ``<timings_dir>/<folder>.json`` (default: its ``timing.json``), apart from its rows.

    Raises RuntimeError when an episode crashed (its rows would be missing from the table).
    """
    from .results import write_rows_atomic
    from .runner import evaluate

    out_dir = Path(out_dir)
    rows: list[dict] = []
    for method in config.methods:
        spec = PolicySpec(method, None, "cpu", config.run)
        for n, tasks in config.task_groups(method).items():
            if not any(allowed_at(t, lv) for t in tasks for lv in config.levels):
                continue  # a group with no task at the audited levels (e.g. L3 only, no Place task there)
            folder = out_dir / (method if n == config.episodes_of(method) else f"{method}_{n}")
            res = evaluate(config.eval_config(method, n, tasks), spec, folder, embeddings=None, progress=progress,
                           log=log, timings=None if timings_dir is None else Path(timings_dir) / f"{folder.name}.json")
            if res.errors:
                raise RuntimeError(f"{len(res.errors)} {method} episode(s) crashed; see {folder / 'errors.csv'}")
            rows += res.rows
    table = audit_table(rows)
    path = Path(table_path) if table_path is not None else out_dir / AUDIT_CSV
    write_rows_atomic(path, table.to_dict(orient="records"), tuple(table.columns))
    return table
