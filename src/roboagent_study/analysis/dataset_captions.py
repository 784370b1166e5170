"""The paragraphs above the dataset notebook's figures (``analysis.captions`` has the rest's),
every number from the collected files or ``reference/paper_numbers.yaml``."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import pandas as pd

from .figures import paragraph as _paragraph


def caption_skill_distribution(skills: pd.DataFrame, paper: Mapping[str, Any]) -> str:
    """``skills``: ``data.report.skill_distribution`` (skill, trajectories, percent)."""
    d = paper.get("dataset") or {}
    total = int(skills["trajectories"].sum()) if len(skills) else 0
    top = skills.sort_values("percent").iloc[-1] if len(skills) else None
    ours = f"{total} trajectories over {int((skills['trajectories'] > 0).sum()) if len(skills) else 0} skills"
    ours += f"; the largest share is {top['skill']} ({top['percent']:.1f}%)." if top is not None else "."
    return _paragraph("Skill distribution", "The share of trajectories of each skill (count above each bar).",
                      f"RoboSet (MT-ACT) holds {d.get('trajectories', '?')} trajectories of {d.get('tasks', '?')} "
                      f"tasks and {d.get('skills', '?')} skills, mostly Pick and Place.", ours)


def caption_sample_demonstration(task: str, instruction: str, steps: int, paper: Mapping[str, Any]) -> str:
    d = paper.get("dataset") or {}
    return _paragraph(f"A demonstration of {task}", "The four views across, five time steps down.",
                      f"{d.get('steps_per_trajectory', '?')} steps per trajectory at {d.get('control_hz', '?')} Hz, "
                      f"views {', '.join(d.get('cameras') or [])}.",
                      f'"{instruction}": {steps} steps, scripted expert.')
