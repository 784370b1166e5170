"""The aggregates of one results folder, written from its rows (``episodes.csv``):

- ``summary.json``: the DVC metrics, scalars only (``metrics.flat_summary``: success, Wilson
  interval and episode count per level, and per condition where there are several), so that
  ``dvc exp show`` / ``dvc metrics show`` have one column per number and no more;
- ``tables.json``: the per-level, per-condition, per-task and per-activity tables
  (``metrics.summary``), an output but not a metric.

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


def write_summaries(out_dir: str | os.PathLike, rows: Iterable[Mapping[str, Any]]) -> tuple[Path, Path]:
    """``summary.json`` and ``tables.json`` of ``out_dir`` from ``rows``; returns their paths."""
    rows = list(rows)
    out_dir = Path(out_dir)
    return (write_json_atomic(out_dir / SUMMARY_JSON, flat_summary(rows)),
            write_json_atomic(out_dir / TABLES_JSON, summary(rows)))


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
