"""A training run's results for the study: its curve and its final numbers, from ``metrics.csv``.

- ``<run>_metrics.csv``: the trainer's log (one row per ``log_every_steps``, ``val_loss`` on the
  rows that end a validation pass) with a ``samples_seen`` column, the x-axis of DVC's training
  plots; where the trainer did not log one it is ``step x batch_size`` (``batch_size`` is the
  global batch, so this is exact for every step but a last, shorter batch of an epoch);
- ``<run>_summary.json``: the DVC metrics of the run, deterministic scalars only (``RUN_METRICS``:
  final validation loss, samples seen);
- ``<run>_run.json``: the run's record, not a metric (``run_record``): the machine it trained on
  (CPU model, its precision flags), its threads and precision, its training set (samples,
  trajectories), how far it trained in samples, steps, frame-epochs and trajectory-epochs, and
  the snapshots it kept (``budget.pt`` among them), each with its own samples and epochs.

Those three are functions of the run (the same run trained again writes the same bytes; the
report stages depend on them). How long it took goes apart, to a file no stage depends on
(``run_timing``, ``timings/train_<run>.json``): wall seconds, samples/s, the wall time of each
snapshot, from the trainer's timings folder (``trainer.TIMINGS``, ``trainer.CLOCK``) or, for a
log written before the trainer kept them apart, from the log's own ``wall_s`` / ``samples_per_s``
columns (which the results' copy of the curve then leaves out).

``roboagent-study train-summary RUN --metrics runs/RUN/metrics.csv [--timings DIR]`` writes them
(the train stages call it); the batch size comes from the run's ``run_config.json``, else from
params.yaml.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from roboagent_study.data.files import timings_path, write_json_atomic, write_text_atomic

#: The run's DVC metrics (as the file holds them, keys sorted): samples seen, final validation loss.
RUN_METRICS = ("samples_seen", "val_loss")
#: What ``run_config.json`` (``training.train.run_training``) holds that the run's record repeats.
RECORD_KEYS = ("machine", "num_threads", "precision", "world_size", "batch_size", "n_train", "n_train_trajectories",
               "n_val", "total_samples")
#: The wall-clock columns of a training log (``trainer.TIMING_COLUMNS`` less the counters), kept
#: out of the results' curve.
CLOCK_COLUMNS = ("wall_s", "samples_per_s")
# The trainer's file names (``trainer.TIMINGS``, ``trainer.CLOCK``; no torch import here).
_TIMINGS, _CLOCK = "timings.csv", "clock.json"


def train_timings_path(name: str, results_dir: str | os.PathLike = "results") -> Path:
    """``<results_dir>/timings/train_<name>.json``: where ``train-summary`` writes a run's times."""
    return timings_path(f"train_{name}", results_dir)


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
    (None when no validation pass finished) and the samples seen at the end."""
    need = {"step", "samples_seen", "val_loss"}
    if missing := sorted(need - set(metrics.columns)):
        raise ValueError(f"a training log needs columns {sorted(need)}; {missing} missing")
    if metrics.empty:
        raise ValueError("the training log has no rows: the run logged no step")
    val = metrics["val_loss"].dropna()
    return {"samples_seen": int(metrics.iloc[-1]["samples_seen"]),
            "val_loss": float(val.iloc[-1]) if len(val) else None}


def batch_size_of(run_config: Mapping[str, Any]) -> int:
    """The trainer's (global) batch size of a training config (``run_config.json``'s ``config``)."""
    from .trainer import TrainerConfig

    return int(TrainerConfig.from_dict(dict(run_config.get("trainer") or {})).batch_size)


def run_record(name: str, metrics: pd.DataFrame, run_config: Mapping[str, Any] | None = None,
               snapshots: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The run's record (``<run>_run.json``): ``run_config.json``'s machine, threads, precision
    and training set (``RECORD_KEYS``; absent for runs from before them), how far the run
    trained (``samples``, ``steps``, ``frame_epochs`` = samples / training samples,
    ``trajectory_epochs`` = samples / training trajectories), and ``snapshots.json``'s snapshots
    (less any wall time an older trainer recorded there: times go to ``run_timing``)."""
    run_config = dict(run_config or {})
    samples = int(metrics.iloc[-1]["samples_seen"]) if len(metrics) else 0
    record: dict[str, Any] = {"run": name, **{k: run_config[k] for k in RECORD_KEYS if k in run_config}}
    n_train, n_traj = run_config.get("n_train"), run_config.get("n_train_trajectories")
    record.update(samples=samples, steps=int(metrics.iloc[-1]["step"]) if len(metrics) else 0,
                  frame_epochs=samples / n_train if n_train else None,
                  trajectory_epochs=samples / n_traj if n_traj else None,
                  snapshots={k: {f: x for f, x in dict(v).items() if f not in CLOCK_COLUMNS}
                             for k, v in sorted(dict(snapshots or {}).items())})
    return record


def run_timing(name: str, metrics: pd.DataFrame, timings_dir: str | os.PathLike | None = None,
               snapshots: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """How long the run took (``timings/train_<run>.json``, read by the run-time tables, no stage's
    dep): ``wall_s`` (resumed segments included), ``samples_per_s`` (the median of the logged
    training windows), ``steps`` and ``samples`` it took them over, and each snapshot's ``wall_s``.
    From the trainer's ``timings.csv`` and ``clock.json`` in ``timings_dir``, else from the log's
    own clock columns (an older log); ``wall_s`` is None where neither has a clock."""
    clock: dict[str, Any] = {}
    rows = metrics
    if timings_dir is not None and (Path(timings_dir) / _TIMINGS).is_file():
        rows = pd.read_csv(Path(timings_dir) / _TIMINGS)
        path = Path(timings_dir) / _CLOCK
        clock = json.loads(path.read_text()) if path.is_file() else {}
    steps = int(metrics.iloc[-1]["step"]) if len(metrics) else 0
    wall = rows["wall_s"].dropna() if "wall_s" in rows else pd.Series(dtype=float)
    last = clock.get("last") or {}
    wall_s = float(last["wall_s"]) if last.get("step") == steps else float(wall.iloc[-1]) if len(wall) else None
    sps = rows["samples_per_s"].dropna() if "samples_per_s" in rows else pd.Series(dtype=float)
    snaps = {k: {"step": v.get("step"), "wall_s": v.get("wall_s")} for k, v in dict(snapshots or {}).items()
             if v.get("wall_s") is not None}   # an older trainer's, in snapshots.json
    snaps.update({k: dict(v) for k, v in dict(clock.get("snapshots") or {}).items()})
    return {"run": name, "wall_s": wall_s, "samples_per_s": float(sps.median()) if len(sps) else None,
            "steps": steps, "samples": int(metrics.iloc[-1]["samples_seen"]) if len(metrics) else 0,
            "snapshots": dict(sorted(snaps.items()))}


def write_run_results(name: str, metrics_csv: str | os.PathLike, out_dir: str | os.PathLike,
                      batch_size: int, run_config: Mapping[str, Any] | None = None,
                      timings_dir: str | os.PathLike | None = None,
                      timings_out: str | os.PathLike | None = None) -> tuple[Path, Path, Path, Path]:
    """``<out_dir>/<name>_metrics.csv``, ``<name>_summary.json`` and ``<name>_run.json`` from a
    run's ``metrics.csv`` (``run_config``: its ``run_config.json``; ``snapshots.json`` is read
    from beside ``metrics.csv``), and the run's times to ``timings_out`` (default
    ``<out_dir>/../timings/train_<name>.json``) from its timings folder ``timings_dir`` (default:
    beside ``metrics.csv``, where a run trained by hand keeps them); each written through a
    temporary file (a kill leaves the old file or the new one)."""
    metrics_csv = Path(metrics_csv)
    if not metrics_csv.is_file():
        raise FileNotFoundError(f"no training log at {metrics_csv}: expected a run's metrics.csv")
    table = with_samples_seen(pd.read_csv(metrics_csv), batch_size)
    summary = run_metrics(table)
    snaps_path = metrics_csv.with_name("snapshots.json")  # trainer.SNAPSHOTS (no torch import here)
    snapshots = json.loads(snaps_path.read_text()) if snaps_path.is_file() else {}
    record = run_record(name, table, run_config, snapshots)
    timing = run_timing(name, table, metrics_csv.parent if timings_dir is None else timings_dir, snapshots)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path, json_path = out_dir / f"{name}_metrics.csv", out_dir / f"{name}_summary.json"
    record_path = out_dir / f"{name}_run.json"
    timing_path = Path(timings_out) if timings_out is not None else train_timings_path(name, out_dir.parent)
    curve = table.drop(columns=[c for c in CLOCK_COLUMNS if c in table])
    write_text_atomic(csv_path, curve.to_csv(index=False, lineterminator="\n"))
    write_json_atomic(json_path, summary)
    write_json_atomic(record_path, record)
    write_json_atomic(timing_path, timing)
    return csv_path, json_path, record_path, timing_path
