"""``make repro``: the study's time on this machine first, then ``dvc repro``, then its wall clock.

``python -m roboagent_study.repro [DVC_ARGS...]``

1. A 30-second benchmark of this machine (MT-ACT's training samples/s, the env's steps/s) and
   the study's estimated time here from it (``analysis.estimate``); ``--no-estimate`` skips it.
2. ``dvc repro DVC_ARGS``, its output streamed as it comes.
3. One row appended to ``results/repro_calls.csv``: start, end, wall seconds, exit status, the
   arguments and this machine's figures (CPU kind, threads, precision, samples/s, steps/s), so
   a study that spans sittings sums its calls and later estimates know the machine it ran on.
   A file of an older layout gets the new columns (its rows leave them empty). A call that re-ran
   ``collect`` (the first stage: a study from an empty cache, or with new demonstrations) starts a new
   generation: the rows of earlier calls, which describe results it replaced, are dropped.

The exit status is ``dvc repro``'s.
"""

from __future__ import annotations

import csv
import datetime as dt
import os
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

CALLS = Path("results/repro_calls.csv")
COLUMNS = ("start_utc", "end_utc", "wall_s", "rc", "args", "cpu_kind", "threads", "precision",
           "train_samples_per_s", "env_steps_per_s")


def append_call(path: Path, row: Mapping[str, Any], new_generation: bool = False) -> None:
    """Append ``row`` to the calls file, upgrading an older header to ``COLUMNS`` (atomically); with
    ``new_generation`` the earlier rows are dropped (the call replaced the results they describe)."""
    rows: list[dict[str, Any]] = []
    if path.exists() and not new_generation:
        with path.open(newline="") as f:
            rows = list(csv.DictReader(f))
    rows.append({k: row.get(k, "") for k in COLUMNS})
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".csv.tmp")
    with tmp.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)


def _utc() -> str:
    return dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def _lock_entry(stage: str, lock: Path = Path("dvc.lock")) -> Any:
    """``stage``'s entry in ``dvc.lock`` (None where it has none)."""
    import yaml

    if not lock.exists():
        return None
    return (yaml.safe_load(lock.read_text()) or {}).get("stages", {}).get(stage)


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    here: dict[str, Any] = {}
    if "--no-estimate" in args:
        args.remove("--no-estimate")
    else:
        from .analysis.estimate import measure, print_estimate, run_estimate
        from .params import load_params

        try:
            here = measure(load_params("params.yaml"))
            print_estimate(run_estimate("params.yaml", here))
        except Exception as err:  # the estimate is a courtesy: the study runs without it
            print(f"(no estimate: {type(err).__name__}: {err})")
        sys.stdout.flush()
    start, t0 = _utc(), time.monotonic()
    collect_before = _lock_entry("collect")
    rc = subprocess.call(["dvc", "repro", *args])
    collect_after = _lock_entry("collect")
    machine = here.get("machine") or {}
    append_call(CALLS, {
        "start_utc": start, "end_utc": _utc(), "wall_s": round(time.monotonic() - t0), "rc": rc,
        "args": " ".join(args), "cpu_kind": machine.get("cpu_kind", ""), "threads": here.get("threads", ""),
        "precision": here.get("precision", ""),
        "train_samples_per_s": "" if "train_samples_per_s" not in here else round(here["train_samples_per_s"], 1),
        "env_steps_per_s": "" if "env_steps_per_s" not in here else round(here["env_steps_per_s"], 1),
    }, new_generation=collect_after is not None and collect_after != collect_before)
    return rc


if __name__ == "__main__":
    sys.exit(main())
