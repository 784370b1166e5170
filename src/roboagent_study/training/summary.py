"""A training run's results for the study: its curve and its final numbers, from ``metrics.csv``.

- ``<run>_metrics.csv``: the trainer's log (one row per ``log_every_steps``, ``val_loss`` on the
  rows that end a validation pass) with a ``samples_seen`` column, the x-axis of DVC's training
  plots; where the trainer did not log one it is ``step x batch_size`` (``batch_size`` is the
  global batch, so this is exact for every step but a last, shorter batch of an epoch);
- ``<run>_summary.json``: the DVC metrics of the run, scalars only (``RUN_METRICS``);
- ``<run>_run.json``: the run's record, not a metric (``run_record``): the machine it trained on
  (CPU model, its precision flags), its threads and precision, its training set (samples,
  trajectories), how far it trained in samples, frame-epochs and trajectory-epochs, and the
  snapshots it kept (``budget.pt`` among them), each with its own samples and epochs.

``roboagent-study train-summary RUN --metrics runs/RUN/metrics.csv`` writes them (the train
stages call it); the batch size comes from the run's ``run_config.json``, else from params.yaml.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

#: The run's DVC metrics: final validation loss, samples seen, optimiser steps, wall seconds.
RUN_METRICS = ("val_loss", "samples_seen", "steps", "wall_s")
#: What ``run_config.json`` (``training.train.run_training``) holds that the run's record repeats.
RECORD_KEYS = ("machine", "num_threads", "precision", "world_size", "batch_size", "n_train", "n_train_trajectories",
               "n_val", "total_samples")


def with_samples_seen(metrics: pd.DataFrame, batch_size: int) -> pd.DataFrame:
    """``metrics`` with a ``samples_seen`` column: the trainer's own ``samples`` count where it
    logged one (exact at an epoch's short last batch), else step x batch size (older logs)."""
    if batch_size < 1:
        raise ValueError(f"batch_size must be >= 1, got {batch_size}")
    if "step" not in metrics:
        raise ValueError(f"a training log needs a `step` column; got columns {list(metrics.columns)}")
    if "samples_seen" in metrics:
        return metrics
    out = metrics.copy()
    seen = out["samples"] if "samples" in out else out["step"].astype(int) * int(batch_size)
    out.insert(list(out.columns).index("step") + 1, "samples_seen", seen)
    return out


def run_metrics(metrics: pd.DataFrame) -> dict[str, Any]:
    """The final numbers of a run's log (``with_samples_seen``'s): the last validation loss
    (None when no validation pass finished), samples seen, steps and wall seconds at the end."""
    need = {"step", "samples_seen", "wall_s", "val_loss"}
    if missing := sorted(need - set(metrics.columns)):
        raise ValueError(f"a training log needs columns {sorted(need)}; {missing} missing")
    if metrics.empty:
        raise ValueError("the training log has no rows: the run logged no step")
    last = metrics.iloc[-1]
    val = metrics["val_loss"].dropna()
    return {"val_loss": float(val.iloc[-1]) if len(val) else None, "samples_seen": int(last["samples_seen"]),
            "steps": int(last["step"]), "wall_s": float(last["wall_s"])}


def batch_size_of(run_config: Mapping[str, Any]) -> int:
    """The trainer's (global) batch size of a training config (``run_config.json``'s ``config``)."""
    from .trainer import TrainerConfig

    return int(TrainerConfig.from_dict(dict(run_config.get("trainer") or {})).batch_size)


def run_record(name: str, metrics: pd.DataFrame, run_config: Mapping[str, Any] | None = None,
               snapshots: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The run's record (``<run>_run.json``): ``run_config.json``'s machine, threads, precision
    and training set (``RECORD_KEYS``; absent for runs from before them), how far the run
    trained (``samples``, ``frame_epochs`` = samples / training samples, ``trajectory_epochs``
    = samples / training trajectories), and ``snapshots.json``'s snapshots."""
    run_config = dict(run_config or {})
    final = run_metrics(metrics)
    record: dict[str, Any] = {"run": name, **{k: run_config[k] for k in RECORD_KEYS if k in run_config}}
    samples = final["samples_seen"]
    n_train, n_traj = run_config.get("n_train"), run_config.get("n_train_trajectories")
    record.update(samples=samples, steps=final["steps"], wall_s=final["wall_s"],
                  frame_epochs=samples / n_train if n_train else None,
                  trajectory_epochs=samples / n_traj if n_traj else None,
                  snapshots={k: dict(v) for k, v in sorted(dict(snapshots or {}).items())})
    return record


def _atomic_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def write_run_results(name: str, metrics_csv: str | os.PathLike, out_dir: str | os.PathLike,
                      batch_size: int, run_config: Mapping[str, Any] | None = None) -> tuple[Path, Path, Path]:
    """``<out_dir>/<name>_metrics.csv``, ``<name>_summary.json`` and ``<name>_run.json`` from a
    run's ``metrics.csv`` (``run_config``: its ``run_config.json``; ``snapshots.json`` is read
    from beside ``metrics.csv``), each written through a temporary file (a kill leaves the old
    file or the new one)."""
    metrics_csv = Path(metrics_csv)
    if not metrics_csv.is_file():
        raise FileNotFoundError(f"no training log at {metrics_csv}: expected a run's metrics.csv")
    table = with_samples_seen(pd.read_csv(metrics_csv), batch_size)
    summary = run_metrics(table)
    snaps_path = metrics_csv.with_name("snapshots.json")  # trainer.SNAPSHOTS (no torch import here)
    snapshots = json.loads(snaps_path.read_text()) if snaps_path.is_file() else {}
    record = run_record(name, table, run_config, snapshots)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path, json_path = out_dir / f"{name}_metrics.csv", out_dir / f"{name}_summary.json"
    record_path = out_dir / f"{name}_run.json"
    tmp = csv_path.with_name(f".{csv_path.name}.tmp")
    table.to_csv(tmp, index=False)
    os.replace(tmp, csv_path)
    _atomic_text(json_path, json.dumps(summary, indent=2) + "\n")
    _atomic_text(record_path, json.dumps(record, indent=2, sort_keys=True, default=str) + "\n")
    return csv_path, json_path, record_path
