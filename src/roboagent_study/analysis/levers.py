"""The training levers compared side by side (issue 31): success per sample and per CPU-minute.

Each lever is a variant of the ablation recipe (``runs.abl_base`` of params.yaml: MT-ACT on the
8 ablation tasks) that changes the policy or the trainer. Every variant trains on the same data,
is evaluated on the same L1 episodes (task, scene seed) and is compared with the base variant
paired by episode. A variant's cost is its samples over its samples/s, measured by ``speed``
below: each variant's training step timed in a process of its own, in alternating rounds, so
the machine's load hits every variant alike (the table takes each variant's best round, the
least disturbed on a shared machine), and its FLOPs per sample (counted, the same anywhere). The learning runs
themselves may share the machine (their success does not depend on its load).

::

    python -m roboagent_study.analysis.levers speed ROOT --variants V.yaml     # ROOT/speed.json
    python -m roboagent_study.analysis.levers table ROOT --base base --out results/benchmarks/levers.json

``ROOT/runs/<variant>/`` holds each run (``run_config.json``, ``metrics.csv``), ``ROOT/evals/<variant>/``
its evaluation (``episodes.csv``); ``V.yaml`` maps a variant name to its ``params`` / ``trainer``
overrides of the base config (``ROOT/<variant>.json``, the config the run trained with).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import statistics
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from ..evaluation.benchmark_note import levers_markdown as markdown
from ..machine import machine_info
from .stats import Rate, difference


def _read_json(path: Path) -> dict[str, Any]:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"{path} is missing") from None
    except json.JSONDecodeError as e:
        raise ValueError(f"{path} is not valid JSON: {e}") from e


def _write_json(path: Path, obj: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(obj, indent=1, sort_keys=True) + "\n")
    os.replace(tmp, path)


def run_record(run_dir: Path) -> dict[str, Any]:
    """What a run trained: samples, steps, epochs, final validation loss, its config."""
    cfg = _read_json(run_dir / "run_config.json")
    with (run_dir / "metrics.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError(f"{run_dir / 'metrics.csv'} has no rows: the run has not trained")
    last = rows[-1]
    val = [float(r["val_loss"]) for r in rows if r.get("val_loss")]
    n_train = int(cfg["n_train"])
    samples = int(float(last["samples"]))
    return {"steps": int(last["step"]), "samples": samples, "frame_epochs": samples / n_train,
            "n_train_samples": n_train, "final_val_loss": val[-1] if val else None,
            "policy": cfg["config"]["policy"]["params"], "trainer": cfg["config"]["trainer"]}


def lever_table(root: str | os.PathLike, base: str = "base", level: str = "L1") -> dict[str, Any]:
    """Every variant of ``root`` that has trained and been evaluated: its success at ``level``
    (Wilson interval), its difference to ``base`` paired by episode, its samples and, where
    ``root/speed.json`` has it, its quiet samples/s and the CPU-minutes its samples cost."""
    root = Path(root)
    speed = _read_json(root / "speed.json") if (root / "speed.json").exists() else {}
    # the best round of each: on a shared machine the least disturbed one is the most repeatable
    rates = (speed.get("best_samples_per_s") or speed.get("samples_per_s") or {})
    flops = (speed.get("flops_per_sample") or {})
    episodes: dict[str, pd.DataFrame] = {}
    for d in sorted((root / "evals").glob("*/episodes.csv")):
        rows = pd.read_csv(d)
        episodes[d.parent.name] = rows[rows["level"] == level]
    if base not in episodes:
        raise ValueError(f"no evaluation of the base variant {base!r} under {root / 'evals'} "
                         f"(found {sorted(episodes)})")
    out = []
    for name, rows in episodes.items():
        record = run_record(root / "runs" / name)
        rate = Rate.of(int(rows["success"].sum()), len(rows))
        row: dict[str, Any] = {"variant": name, **record, "episodes": rate.n, "successes": rate.successes,
                               "success": rate.rate, "ci_low": rate.lo, "ci_high": rate.hi}
        if name != base:
            d = difference(rows, episodes[base])
            row.update(vs_base=d.diff, vs_base_low=d.lo, vs_base_high=d.hi, vs_base_paired=d.paired)
        if flops.get(name):
            row["gflop_per_sample"] = flops[name] / 1e9
        sps = rates.get(name)
        if sps:
            row["quiet_samples_per_s"] = sps
            row["cpu_minutes"] = record["samples"] / sps / 60.0
            row["success_per_cpu_minute"] = rate.rate / row["cpu_minutes"]
        out.append(row)
    return {"level": level, "base": base, "variants": out, "speed_machine": speed.get("machine"),
            "speed_threads": speed.get("threads")}


def _time_variant(conn, params: Mapping[str, Any], trainer: Mapping[str, Any], threads: int) -> None:
    import torch

    from ..training.benchmark import _Recipe

    torch.set_num_threads(threads)
    recipe = _Recipe(params, trainer.get("precision", "auto"), bool(trainer.get("channels_last", False)),
                     int(trainer.get("batch_size", 8)))
    recipe.steps(1)
    conn.send((recipe.precision, recipe.flops_per_sample()))
    while (n := conn.recv()) is not None:
        conn.send(recipe.steps(n))


def measure_speed(root: str | os.PathLike, names: Sequence[str], threads: int = 2, rounds: int = 6,
                  steps: int = 3) -> dict[str, Any]:
    """Training samples/s of each variant's config (``root/<name>.json``): one process per
    variant, timed in ``rounds`` alternating rounds of ``steps`` steps (medians); written to
    ``root/speed.json`` with the machine and the precision each ran in."""
    import multiprocessing as mp

    root = Path(root)
    ctx = mp.get_context("spawn")
    workers = {}
    try:
        for name in names:
            cfg = _read_json(root / f"{name}.json")
            parent, child = ctx.Pipe()
            p = ctx.Process(target=_time_variant, args=(child, cfg["policy"]["params"], cfg["trainer"], threads),
                            daemon=True)
            p.start()
            workers[name] = (p, parent)
        first = {name: conn.recv() for name, (_, conn) in workers.items()}
        precision = {name: p for name, (p, _) in first.items()}
        flops = {name: f for name, (_, f) in first.items()}
        samples: dict[str, list[float]] = {name: [] for name in names}
        t0 = time.time()
        for _ in range(rounds):
            for name, (_, conn) in workers.items():
                conn.send(steps)
                samples[name].append(conn.recv())
    finally:
        for p, conn in workers.values():
            try:
                conn.send(None)
            except OSError:
                pass
            p.join(timeout=10)
    out = {"machine": machine_info(), "threads": threads, "rounds": samples, "precision": precision,
           "flops_per_sample": flops,
           "samples_per_s": {n: statistics.median(v) for n, v in samples.items()},
           "best_samples_per_s": {n: max(v) for n, v in samples.items()},
           "seconds": round(time.time() - t0)}
    _write_json(root / "speed.json", out)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m roboagent_study.analysis.levers", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    sp = sub.add_parser("speed", help="time every variant's training step (ROOT/speed.json)")
    sp.add_argument("root")
    sp.add_argument("names", nargs="+", help="variants (ROOT/<name>.json)")
    sp.add_argument("--threads", type=int, default=2)
    sp.add_argument("--rounds", type=int, default=6)
    tp = sub.add_parser("table", help="the side-by-side table (JSON)")
    tp.add_argument("root")
    tp.add_argument("--base", default="base")
    tp.add_argument("--level", default="L1")
    tp.add_argument("--out", required=True)
    args = parser.parse_args(argv)
    try:
        if args.command == "speed":
            out = measure_speed(args.root, args.names, args.threads, args.rounds)
            for n, v in out["samples_per_s"].items():
                print(f"{n}: {v:.1f} samples/s ({out['precision'][n]})")
        else:
            table = lever_table(args.root, args.base, args.level)
            _write_json(Path(args.out), table)
            print("\n".join(markdown(table)))
    except (ValueError, FileNotFoundError) as err:
        print(f"levers: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
