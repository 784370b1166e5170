"""The aggregates of one results folder, written from its rows (``episodes.csv``):

- ``summary.json``: the DVC metrics, the success rate only, per level (and per condition where
  there are several; whole activities under ``activities``): ``L1.success``, ``L1.blocked_1.success``,
  so that ``dvc exp show`` has one column per success rate of every evaluation and no more;
- ``tables.json``: an output but not a metric: ``levels``, the same entries with their 95% Wilson
  interval and episode count (``metrics.flat_summary``: ``ci_low``, ``ci_high``, ``n``), and the
  per-level, per-condition, per-task and per-activity tables (``metrics.summary``).

``roboagent-study eval-summary FOLDER ...`` rewrites both from the rows already there.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from .metrics import flat_summary, summary
from .results import EPISODES_CSV, read_rows, write_json_atomic

SUMMARY_JSON = "summary.json"
TABLES_JSON = "tables.json"
#: What ``summary.json`` keeps of each entry of ``metrics.flat_summary`` (the rest: ``tables.json``'s ``levels``).
METRIC_FIELDS = ("success",)


def metric_summary(flat: Mapping[str, Any]) -> dict[str, Any]:
    """``flat`` (``metrics.flat_summary``) with each entry cut to ``METRIC_FIELDS``: ``summary.json``."""
    if "success" in flat:
        return {k: flat[k] for k in METRIC_FIELDS}
    return {k: metric_summary(v) for k, v in flat.items()}


def tables(rows: Iterable[Mapping[str, Any]]) -> dict[str, Any]:
    """``tables.json``: ``levels`` (every entry of ``summary.json`` with its interval and episodes),
    then the tables of ``metrics.summary``."""
    rows = list(rows)
    return {"levels": flat_summary(rows), **summary(rows)}


def write_summaries(out_dir: str | os.PathLike, rows: Iterable[Mapping[str, Any]]) -> tuple[Path, Path]:
    """``summary.json`` and ``tables.json`` of ``out_dir`` from ``rows``; returns their paths."""
    rows = list(rows)
    out_dir = Path(out_dir)
    written = tables(rows)
    return (write_json_atomic(out_dir / SUMMARY_JSON, metric_summary(written["levels"])),
            write_json_atomic(out_dir / TABLES_JSON, written))


def rewrite_summaries(folder: str | os.PathLike) -> tuple[Path, Path]:
    """Recompute a results folder's ``summary.json`` and ``tables.json`` from its ``episodes.csv``."""
    folder = Path(folder)
    if not (folder / EPISODES_CSV).is_file():
        raise FileNotFoundError(f"no {EPISODES_CSV} in {folder}: expected an evaluation's results folder "
                                "(results/evaluation/<name>)")
    rows = read_rows(folder / EPISODES_CSV)
    if not rows:
        raise ValueError(f"{folder / EPISODES_CSV} holds no rows: nothing to summarise")
    return write_summaries(folder, rows)
