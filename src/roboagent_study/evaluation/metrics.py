"""Aggregates of per-episode rows, each with a 95% Wilson score interval.

Every table here is computed from ``episodes.csv`` rows (``results.EPISODE_COLUMNS``) and
nothing else, so it can be recomputed for any subset, pooled over runs, or re-drawn by
``analysis.eval_tables`` without re-running an episode.

Per activity, task rows count towards every activity their task belongs to (the paper's
per-activity bars average over the activity's tasks); whole-activity episodes (``kind ==
"activity"``) are summarised separately by ``activity_table``.

A ``perturbed`` episode whose perturbation was not applied (skipped, or the episode ended
before it: ``conditions.perturbation_applied``) measured nothing about perturbations: it is
left out of every rate (``measured``) and counted by ``perturbation_table``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import pandas as pd

from .conditions import perturbation_applied
from .results import EPISODE_COLUMNS, TIMING_COLUMNS

Z95 = 1.959963984540054  # two-sided 95% normal quantile


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion; (0, 1) when ``n == 0``.

    >>> [round(v, 3) for v in wilson_interval(8, 10)]
    [0.49, 0.943]
    """
    if n < 0 or successes < 0 or successes > n:
        raise ValueError(f"need 0 <= successes <= n, got {successes}/{n}")
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    z2 = z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def to_frame(rows: Iterable[Mapping[str, Any]] | pd.DataFrame) -> pd.DataFrame:
    if isinstance(rows, pd.DataFrame):
        df = rows.copy()
    else:  # rows in memory also carry their timing (an evaluation's new rows); episodes.csv's do not
        rows = list(rows)
        timed = [c for c in TIMING_COLUMNS if rows and c in rows[0]]
        df = pd.DataFrame(rows, columns=[*EPISODE_COLUMNS, *timed])
    for c in ("task", "skill", "activity", "blocked_views", "perturbation"):
        if c in df:
            df[c] = df[c].fillna("").astype(str)
    return df


def _rate_table(df: pd.DataFrame, by: Sequence[str]) -> pd.DataFrame:
    cols = [*by, "n", "successes", "success_rate", "ci_low", "ci_high"]
    if df.empty:
        return pd.DataFrame(columns=cols)
    g = df.groupby(list(by), sort=True, dropna=False)["success"].agg(["count", "sum"]).reset_index()
    g = g.rename(columns={"count": "n", "sum": "successes"})
    g["n"] = g["n"].astype(int)
    g["successes"] = g["successes"].astype(int)
    g["success_rate"] = g["successes"] / g["n"]
    ci = [wilson_interval(s, n) for s, n in zip(g["successes"], g["n"])]
    g["ci_low"] = [lo for lo, _ in ci]
    g["ci_high"] = [hi for _, hi in ci]
    return g[cols]


def measured(df: pd.DataFrame) -> pd.DataFrame:
    """The rows that measure their condition: all but perturbed episodes left unperturbed."""
    if df.empty or "condition" not in df or "perturbation" not in df:
        return df
    unperturbed = (df["condition"] == "perturbed") & ~df["perturbation"].map(perturbation_applied)
    return df[~unperturbed]


def _tasks(df: pd.DataFrame) -> pd.DataFrame:
    return measured(df[df["kind"] == "task"])


def perturbation_table(rows, by: Sequence[str] = ("method", "run", "level")) -> pd.DataFrame:
    """Perturbed episodes per group: how many, how many were really perturbed (and so count in
    the rate), how many were skipped or ended before the perturbation step."""
    cols = [*by, "episodes", "applied", "not_applied"]
    df = to_frame(rows)
    df = df[df["condition"] == "perturbed"] if not df.empty else df
    if df.empty:
        return pd.DataFrame(columns=cols)
    df = df.assign(applied=df["perturbation"].map(perturbation_applied).astype(int))
    g = df.groupby(list(by), sort=True).agg(episodes=("applied", "size"), applied=("applied", "sum")).reset_index()
    g["not_applied"] = g["episodes"] - g["applied"]
    return g[cols]


def task_table(rows, by: Sequence[str] = ("method", "run", "level", "condition")) -> pd.DataFrame:
    """Success per task (and skill) within each ``by`` group."""
    return _rate_table(_tasks(to_frame(rows)), [*by, "task", "skill"])


def level_table(rows, by: Sequence[str] = ("method", "run", "level", "condition")) -> pd.DataFrame:
    """Success pooled over the tasks of each level (equal episodes per task: the mean over tasks)."""
    return _rate_table(_tasks(to_frame(rows)), list(by))


def method_table(rows, by: Sequence[str] = ("method", "level", "condition")) -> pd.DataFrame:
    """Success per method pooled over its runs (seeds) -- the study grid's headline numbers."""
    return _rate_table(_tasks(to_frame(rows)), list(by))


def condition_table(rows, by: Sequence[str] = ("method", "run", "condition")) -> pd.DataFrame:
    """Success per robustness condition, pooled over levels and tasks."""
    return _rate_table(_tasks(to_frame(rows)), list(by))


def activity_task_table(rows, by: Sequence[str] = ("method", "run", "level", "condition")) -> pd.DataFrame:
    """Success of the task episodes grouped by activity (a task counts in each of its activities)."""
    df = _tasks(to_frame(rows))
    df = df[df["activity"] != ""].assign(activity=lambda d: d["activity"].str.split(";")).explode("activity")
    return _rate_table(df, [*by, "activity"])


def activity_table(rows, by: Sequence[str] = ("method", "run", "level", "condition")) -> pd.DataFrame:
    """Whole-activity episodes: full-activity success (Wilson) and mean tasks completed."""
    df = to_frame(rows)
    df = measured(df[df["kind"] == "activity"])
    out = _rate_table(df, [*by, "activity"])
    if df.empty:
        return out.assign(mean_tasks_completed=[], n_tasks=[])
    extra = df.groupby([*by, "activity"], sort=True).agg(mean_tasks_completed=("tasks_completed", "mean"),
                                                         n_tasks=("n_tasks", "max")).reset_index()
    return out.merge(extra, on=[*by, "activity"])


def activity_progress_table(rows, by: Sequence[str] = ("method", "run", "level", "condition")) -> pd.DataFrame:
    """Whole-activity episodes: share of episodes that got through the first k tasks, k = 1..n."""
    df = to_frame(rows)
    df = measured(df[df["kind"] == "activity"])
    recs = []
    for keys, g in df.groupby([*by, "activity"], sort=True):
        n_tasks = int(g["n_tasks"].max())
        for k in range(1, n_tasks + 1):
            s, n = int((g["tasks_completed"] >= k).sum()), len(g)
            lo, hi = wilson_interval(s, n)
            recs.append({**dict(zip([*by, "activity"], keys)), "tasks": k, "n": n, "successes": s,
                         "success_rate": s / n, "ci_low": lo, "ci_high": hi})
    return pd.DataFrame(recs, columns=[*by, "activity", "tasks", "n", "successes", "success_rate", "ci_low",
                                       "ci_high"])


def timing_summary(rows, wall_s: float | None = None, workers: int | None = None) -> dict[str, float]:
    """Where the time went, from the rows' timing columns: seconds per part, each part's share
    of the episodes' wall time, and episodes per minute (of ``wall_s``, the run's elapsed time,
    when given; else of the summed episode time divided by ``workers``)."""
    df = to_frame(rows)
    n = len(df)
    total = float(df["wall_s"].sum()) if n else 0.0
    out: dict[str, float] = {"episodes": n, "steps": int(df["steps"].sum()) if n else 0,
                             "episode_s_total": total}
    for c in TIMING_COLUMNS[1:]:
        part = float(df[c].sum()) if n else 0.0
        out[c] = part
        out[c.replace("_s", "_share")] = part / total if total else 0.0
    other = total - sum(out[c] for c in TIMING_COLUMNS[1:])
    out["other_s"], out["other_share"] = other, (other / total if total else 0.0)
    if wall_s:
        out["elapsed_s"] = wall_s
        out["episodes_per_min"] = 60.0 * n / wall_s
        out["steps_per_s"] = out["steps"] / wall_s
    elif workers and total:
        out["episodes_per_min"] = 60.0 * n * workers / total
    return out


def summary(rows) -> dict[str, Any]:
    """Every headline table of one results folder, as plain containers (for ``tables.json``; no
    timing: that goes to the evaluation's timing file, ``timing_summary``)."""
    def records(df: pd.DataFrame) -> list[dict]:
        return df.to_dict(orient="records")

    return {"by_level": records(level_table(rows)), "by_condition": records(condition_table(rows)),
            "by_task": records(task_table(rows)), "by_activity_tasks": records(activity_task_table(rows)),
            "activities": records(activity_table(rows))}


#: The scalars kept per level (and condition) in ``flat_summary``.
FLAT_FIELDS = ("success", "ci_low", "ci_high", "n")


def flat_summary(rows) -> dict[str, Any]:
    """One results folder's headline numbers as nested scalars only, so that DVC (which
    flattens dicts but drops lists) shows every one, e.g. ``L1.success``, ``L1.ci_low``,
    ``L1.ci_high``, ``L1.n``. Conditions become a level's sub-keys (``L1.blocked_1.success``)
    only where the rows hold several; whole-activity episodes go under ``activities.<level>``.
    Per-task and per-activity tables are ``summary``'s (not metrics: hundreds of columns)."""
    df = to_frame(rows)
    out: dict[str, Any] = _flat_rates(df[df["kind"] == "task"])
    activities = _flat_rates(df[df["kind"] == "activity"])
    if activities:
        out["activities"] = activities
    return out


def _flat_rates(df: pd.DataFrame) -> dict[str, Any]:
    """``{level: {success, ci_low, ci_high, n}}``, or ``{level: {condition: {...}}}`` where the
    rows hold several conditions."""
    per_condition = df["condition"].nunique() > 1
    out: dict[str, Any] = {}
    for r in _rate_table(df, ["level", "condition"]).itertuples(index=False):
        entry = {"success": float(r.success_rate), "ci_low": float(r.ci_low), "ci_high": float(r.ci_high),
                 "n": int(r.n)}
        if per_condition:
            out.setdefault(str(r.level), {})[str(r.condition)] = entry
        else:
            out[str(r.level)] = entry
    return out
