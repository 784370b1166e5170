"""Dataset statistics for the dataset report (notebook 01): computed from the files alone, and the
attempts collect made per task (from its ``collect_summary.json``)."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import numpy as np

from .roboset import ATTR_SCENE, ATTR_SKILL, ATTR_TASK, find_files, iter_named_trials, read_file_attrs


def dataset_summary(root: str | Path) -> dict:
    """Trajectories, tasks, skills, scenes and steps of a RoboSet folder, per skill and task."""
    files = find_files(root)
    if not files:
        raise FileNotFoundError(f"no .h5 files under {root}")
    per_task: Counter = Counter()
    per_skill: Counter = Counter()
    scenes, steps, augmented = set(), [], 0
    skill_of = {}
    for f in files:
        attrs = read_file_attrs(f)
        for _, trial in iter_named_trials(f, load_images=False, load_depth=False):
            a = {**attrs, **trial.attrs}
            task, skill = a.get(ATTR_TASK, "?"), a.get(ATTR_SKILL, "?")
            per_task[task] += 1
            per_skill[skill] += 1
            skill_of[task] = skill
            scenes.add(a.get(ATTR_SCENE))
            steps.append(trial.num_steps)
            augmented += bool(a.get("augmented", False))
    return {
        "trajectories": int(sum(per_task.values())), "tasks": len(per_task), "skills": len(per_skill),
        "scenes": len(scenes), "mean_steps": float(np.mean(steps)), "total_steps": int(np.sum(steps)),
        "augmented": augmented, "per_skill": dict(per_skill), "per_task": dict(per_task), "skill_of": skill_of,
        "files": len(files), "bytes": int(sum(f.stat().st_size for f in files)),
    }


def landscape_rows(summary: dict, paper_rows: list[dict]) -> list[dict]:
    """The paper's dataset-landscape table with the simulated dataset's row computed from the data."""
    ours = {"name": "RoboSet-sim (this study)", "trajectories": summary["trajectories"], "tasks": summary["tasks"],
            "skills": summary["skills"], "scenes": summary["scenes"], "source": "Scripted (sim)"}
    return [ours] + [dict(r) for r in paper_rows]


def skill_distribution(summary: dict, skills_order) -> list[dict]:
    total = sum(summary["per_skill"].values())
    return [{"skill": s, "trajectories": summary["per_skill"].get(s, 0),
             "percent": 100.0 * summary["per_skill"].get(s, 0) / total} for s in skills_order]


#: A task whose scripted expert failed more than this share of collect's attempts is flagged.
EXPERT_FAILURE_FLAG = 0.10


def read_collect_summary(root: str | Path) -> dict | None:
    """``collect_summary.json`` of a collected folder (None where there is none: real data)."""
    path = Path(root) / "collect_summary.json"
    if not path.exists():
        return None
    return json.loads(path.read_text())


def collect_attempts(collect_summary: dict, skill_of: dict | None = None,
                     flag: float = EXPERT_FAILURE_FLAG) -> list[dict]:
    """Per task, the attempts collect itself made: kept, failed, failure rate, flagged above ``flag``.

    Reads only ``per_task`` (``{task: {kept, failed}}``) of ``collect_summary.json``: the counts of
    the collect run that wrote it (a resumed run counts the units it ran, ``units_skipped_existing``
    says how many it did not). Rows from the highest failure rate down, then by task.
    """
    per_task = collect_summary.get("per_task")
    if not isinstance(per_task, dict):
        raise ValueError(f"collect_summary has no per_task mapping of {{task: {{kept, failed}}}}: {per_task!r}")
    rows = []
    for task, d in per_task.items():
        if not isinstance(d, dict) or not {"kept", "failed"} <= set(d):
            raise ValueError(f"collect_summary per_task[{task!r}] lacks kept / failed: {d!r}")
        kept, failed = int(d["kept"]), int(d["failed"])
        attempts = kept + failed
        rate = failed / attempts if attempts else 0.0
        row = {"task": task, "attempts": attempts, "kept": kept, "failed": failed, "failure_rate": rate,
               "flagged": rate > flag}
        if skill_of is not None:
            row = {"task": task, "skill": skill_of.get(task, "?"), **{k: v for k, v in row.items() if k != "task"}}
        rows.append(row)
    return sorted(rows, key=lambda r: (-r["failure_rate"], r["task"]))
