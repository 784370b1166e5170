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


def caption_collect_failures(table: pd.DataFrame, flag: float, summary: Mapping[str, Any],
                             notes: Mapping[str, str] | None = None) -> str:
    """``table``: ``data.report.collect_attempts``; ``summary``: ``collect_summary.json``;
    ``notes``: why a flagged task's expert fails where that is the scene's doing (task -> sentence)."""
    attempts, failed = int(table["attempts"].sum()), int(table["failed"].sum())
    flagged = table[table["flagged"]]
    ours = (f"collect made {attempts} attempts over {len(table)} tasks and discarded {failed} "
            f"({failed / attempts:.1%})" if attempts else "collect made no attempts")
    if len(flagged):
        ours += f"; above {flag:.0%}: " + ", ".join(
            f"{r.task} ({int(r.failed)}/{int(r.attempts)}, {r.failure_rate:.0%})" for r in flagged.itertuples()) + "."
    else:
        ours += f"; no task's expert failed more than {flag:.0%} of its attempts."
    for task in flagged["task"]:
        if notes and task in notes:
            ours += f" {task}: {notes[task]}"
    skipped = int(summary.get("units_skipped_existing") or 0)
    if skipped:
        ours += (f" The counts are the last collect run's: it resumed and skipped {skipped} of "
                 f"{summary.get('units', '?')} files already written.")
    return _paragraph("Expert failures while collecting",
                      "Per task, the share of collect's attempts whose scripted demonstration failed (and was "
                      "replaced by another seed); failed / attempts beside each bar, tasks above the dashed line "
                      "flagged.",
                      "The paper's demonstrations are teleoperated; it reports no failure rate.", ours)
