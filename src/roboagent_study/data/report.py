"""Dataset statistics for the dataset report (notebook 01): computed from the files alone."""

from __future__ import annotations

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
