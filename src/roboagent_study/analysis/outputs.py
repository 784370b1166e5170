"""Which notebook writes which figure and table (each one file of ``results/figures`` and
``results/tables``, written by exactly one stage). ``dvc.yaml`` lists the same files as each
notebook stage's outs (``tests/test_notebook_stages.py`` checks), and each notebook ends with
``check_written``, so a figure it forgot to write fails the stage instead of going stale.
"""

from __future__ import annotations

import os
from pathlib import Path

FIGURE_FORMATS = ("png", "pdf")
TABLE_FORMATS = ("csv", "md")

#: notebook -> {"figures": names, "tables": names} (no suffix; under <report.out>/figures, /tables)
NOTEBOOK_OUTPUTS: dict[str, dict[str, tuple[str, ...]]] = {
    "03_training": {
        "figures": ("training_curves", "training_time"),
        "tables": ("training_times", "budgets", "hyperparameters", "search", "training_time", "training_doublings"),
    },
    "04_evaluation": {
        "figures": ("l1_comparison", "levels_l1_l3", "l4", "activities_by_level", "skills", "universal_per_task",
                    "robustness", "whole_activities", "rollout_strip"),
        "tables": ("evaluations", "main_by_level", "l1_comparison", "l4_by_task", "activity_by_level",
                   "skill_by_level", "universal_per_task", "robustness", "whole_activities", "activity_progress",
                   "seeds"),
    },
    "05_ablations": {"figures": ("ablations", "data_size"), "tables": ("ablations", "data_size")},
    "06_plasticity": {
        "figures": ("plasticity_new_task", "plasticity_original", "plasticity_activities",
                    "heat_soup_single_vs_multi"),
        "tables": ("plasticity_new_task", "plasticity_original", "plasticity_activities", "heat_soup"),
    },
    "07_report": {"figures": ("run_times",), "tables": ("claims", "paper_vs_ours", "power", "run_times")},
}
#: The folder (under ``<report.out>``) of the rollout GIFs the evaluation notebook keeps.
VIDEOS = "videos"


def output_files(notebook: str, out: str | os.PathLike = "results") -> list[Path]:
    """Every figure and table file ``notebook`` writes, under ``out``."""
    if notebook not in NOTEBOOK_OUTPUTS:
        raise KeyError(f"no outputs registered for notebook {notebook!r}; have {sorted(NOTEBOOK_OUTPUTS)}")
    spec, base = NOTEBOOK_OUTPUTS[notebook], Path(out)
    return [*(base / "figures" / f"{n}.{s}" for n in spec["figures"] for s in FIGURE_FORMATS),
            *(base / "tables" / f"{n}.{s}" for n in spec["tables"] for s in TABLE_FORMATS)]


def report_figures(out: str | os.PathLike = "results") -> dict[str, str]:
    """Every notebook's figures, in the study's order: name -> PNG path relative to ``out``
    (REPORT.md's links)."""
    return {n: f"figures/{n}.png" for spec in NOTEBOOK_OUTPUTS.values() for n in spec["figures"]}


def check_written(notebook: str, out: str | os.PathLike = "results") -> list[Path]:
    """The files of ``output_files``; FileNotFoundError naming those the notebook did not write."""
    files = output_files(notebook, out)
    missing = [str(p) for p in files if not p.is_file()]
    if missing:
        raise FileNotFoundError(f"{notebook} did not write {missing} (registered in analysis/outputs.py)")
    return files
