"""Evaluation tables and figures, from saved ``episodes.csv`` rows only.

``load_episodes`` pools the rows of one or more results folders; ``write_tables`` writes the
aggregate tables of ``evaluation.metrics`` beside them; each ``fig_*`` takes one such table
and returns a Figure, so figures are re-drawn without re-running an episode.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ..evaluation import metrics  # noqa: E402
from ..evaluation.results import EPISODES_CSV, read_rows  # noqa: E402

LEVEL_ORDER = ("train", "L1", "L2", "L3", "L4")
CONDITION_ORDER = ("none", "blocked_1", "blocked_2", "blocked_3", "perturbed")

#: Table name -> function of the rows (``evaluation.metrics``).
TABLES = {
    "by_level": metrics.level_table,
    "by_method": metrics.method_table,
    "by_condition": metrics.condition_table,
    "by_task": metrics.task_table,
    "by_activity_tasks": metrics.activity_task_table,
    "activities": metrics.activity_table,
    "activity_progress": metrics.activity_progress_table,
}


def load_episodes(paths: str | os.PathLike | Iterable[str | os.PathLike]) -> pd.DataFrame:
    """Rows of ``episodes.csv`` files or results folders (each folder's ``episodes.csv``), pooled."""
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    rows = []
    for p in paths:
        p = Path(p)
        f = p / EPISODES_CSV if p.is_dir() else p
        if not f.is_file():
            raise FileNotFoundError(f"no {EPISODES_CSV} at {f}")
        rows.extend(read_rows(f))
    return metrics.to_frame(rows)


def write_tables(rows, out_dir: str | os.PathLike) -> dict[str, Path]:
    """Every table of ``TABLES`` as ``<out_dir>/<name>.csv``; returns the paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {}
    for name, fn in TABLES.items():
        path = out_dir / f"{name}.csv"
        fn(rows).to_csv(path, index=False, float_format="%.4f")
        paths[name] = path
    return paths


def _bars(ax, table: pd.DataFrame, x: str, order: Iterable[str], group: str = "method") -> None:
    xs = [v for v in order if v in set(table[x])]
    groups = sorted(table[group].unique()) if group in table else [""]
    width = 0.8 / max(1, len(groups))
    for gi, g in enumerate(groups):
        sub = table[table[group] == g] if group in table else table
        sub = sub.set_index(x)
        rate = np.array([sub["success_rate"].get(v, np.nan) for v in xs], float)
        lo = np.array([sub["ci_low"].get(v, np.nan) for v in xs], float)
        hi = np.array([sub["ci_high"].get(v, np.nan) for v in xs], float)
        pos = np.arange(len(xs)) + (gi - (len(groups) - 1) / 2) * width
        ax.bar(pos, 100 * rate, width, label=str(g), yerr=100 * np.vstack([rate - lo, hi - rate]), capsize=3)
    ax.set_xticks(np.arange(len(xs)), xs)
    ax.set_ylim(0, 105)
    ax.set_ylabel("success (%), 95% Wilson interval")
    if len(groups) > 1:
        ax.legend(frameon=False)


def _check(table: pd.DataFrame, needed: Iterable[str], what: str) -> None:
    missing = [c for c in needed if c not in table]
    if missing:
        raise ValueError(f"{what} needs columns {missing}; got {list(table.columns)}")


def fig_success_by_level(table: pd.DataFrame, condition: str = "none") -> Figure:
    """Success per level and method (``metrics.method_table`` or ``level_table``), one condition."""
    _check(table, ("level", "success_rate", "ci_low", "ci_high"), "fig_success_by_level")
    if "condition" in table:
        table = table[table["condition"] == condition]
    if "run" in table and "method" in table and table.groupby("method")["run"].nunique().max() > 1:
        raise ValueError("several runs per method: pass metrics.method_table(rows), which pools them")
    fig, ax = plt.subplots(figsize=(6, 3.2))
    _bars(ax, table, "level", LEVEL_ORDER)
    ax.set_title(f"Success by generalization level (condition: {condition})")
    fig.tight_layout()
    return fig


def fig_success_by_condition(table: pd.DataFrame) -> Figure:
    """Success per robustness condition and method (``metrics.condition_table``)."""
    _check(table, ("condition", "success_rate", "ci_low", "ci_high"), "fig_success_by_condition")
    fig, ax = plt.subplots(figsize=(6.5, 3.2))
    _bars(ax, table, "condition", CONDITION_ORDER)
    ax.set_title("Robustness: blocked camera views and perturbations")
    fig.tight_layout()
    return fig


def fig_activity_progress(table: pd.DataFrame, condition: str = "none") -> Figure:
    """Share of whole-activity episodes through their first k tasks (``activity_progress_table``)."""
    _check(table, ("activity", "tasks", "success_rate"), "fig_activity_progress")
    if "condition" in table:
        table = table[table["condition"] == condition]
    fig, ax = plt.subplots(figsize=(6, 3.2))
    keys = [c for c in ("method", "level", "activity") if c in table]
    for key, g in table.groupby(keys):
        g = g.sort_values("tasks")
        ax.plot(g["tasks"], 100 * g["success_rate"], marker="o", label=" ".join(map(str, np.atleast_1d(key))))
    ax.set_xlabel("tasks of the activity completed (at least)")
    ax.set_ylabel("episodes (%)")
    ax.set_ylim(0, 105)
    ax.set_title("Whole activities: how far episodes get")
    ax.legend(frameon=False, fontsize=7)
    fig.tight_layout()
    return fig


def fig_time_split(timing: dict) -> Figure:
    """Where evaluation time goes (``metrics.timing_summary`` / ``timing.json``)."""
    parts = [p for p in ("render", "sim", "policy", "reset", "other") if f"{p}_share" in timing]
    fig, ax = plt.subplots(figsize=(6, 2.2))
    left = 0.0
    for p in parts:
        share = max(0.0, float(timing[f"{p}_share"]))
        ax.barh([0], [100 * share], left=[left], label=f"{p} {share:.0%}")
        left += 100 * share
    ax.set_xlim(0, 100)
    ax.set_yticks([])
    ax.set_xlabel("share of episode time (%)")
    rate = timing.get("episodes_per_min")
    ax.set_title(f"{rate:.1f} episodes/min" if rate else "time split")
    fig.legend(frameon=False, ncol=len(parts), fontsize=8, loc="lower center")
    fig.subplots_adjust(left=0.05, right=0.95, top=0.8, bottom=0.45)
    return fig
