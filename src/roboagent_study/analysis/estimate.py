"""How long the study will take on this machine, from a 30-second benchmark (``make repro`` prints it).

The committed study's stage times (``results/tables/run_times.csv``) were measured on one
machine; this one may train or render at another speed (a Xeon with AMX trained MT-ACT ~3x
faster than an AMD EPYC without AVX-512). The estimate scales every stage of the committed
generation by two things:

* the work params.yaml asks for now against what the committed stage did: training samples
  (from each run's budget), evaluation episodes (from each evaluation's plan), demonstrations;
* this machine's speed against the committed machine's: the MT-ACT recipe's training
  samples/s (training stages) and the env's steps/s with four cameras (rollouts, collection,
  augmentation), both measured here now and there by the same benchmark: each ``make repro``
  call records its machine's figures beside its wall clock in ``results/repro_calls.csv``
  (``roboagent_study.repro``); a file without them falls back to the committed benchmarks of
  ``results/benchmarks/`` (``training*.json``, ``sim.json``), which the estimate then names.

The time DVC, process start-up and data loading add to the stage times is taken as the
committed study's wall clock (``results/repro_calls.csv``) less its stage sum, scaled like
training. It is an estimate (the host's share of the CPU alone swings a run by +-30%); the
measured wall clock goes to ``results/repro_calls.csv`` as before.

::

    python -m roboagent_study.analysis.estimate [--json] [--write results/benchmarks/repro_estimate.json]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from ..machine import machine_info

RUN_TIMES = Path("results/tables/run_times.csv")
TRAINING = Path("results/training")
BENCHMARKS = Path("results/benchmarks")
REPRO_CALLS = Path("results/repro_calls.csv")
#: The machine columns ``repro`` adds to each row of ``results/repro_calls.csv``.
MACHINE_COLUMNS = ("cpu_kind", "threads", "precision", "train_samples_per_s", "env_steps_per_s")


def measure(params: Mapping[str, Any], seconds: float = 20.0) -> dict[str, Any]:
    """This machine's training samples/s (params.yaml's MT-ACT, its trainer's precision, batch
    and threads) and env steps/s (four cameras at the collect image size), about ``seconds``."""
    import torch

    from ..sim.benchmark import benchmark as sim_benchmark
    from ..training.benchmark import _Recipe

    trainer = dict(params.get("trainer") or {})
    threads = trainer.get("num_threads") or os.cpu_count() or 1
    torch.set_num_threads(int(threads))
    recipe = _Recipe(dict(params["policies"]["mt_act"]), trainer.get("precision", "fp32"),
                     bool(trainer.get("channels_last", False)), int(trainer.get("batch_size", 8)))
    recipe.steps(1)
    rates, t0 = [], time.perf_counter()
    while time.perf_counter() - t0 < seconds * 0.7 or len(rates) < 3:
        rates.append(recipe.steps(2))
    image = tuple(dict(params.get("collect") or {}).get("image_size") or (72, 128))
    sim = sim_benchmark(image_size=image, rounds=3, steps=10, diff_steps=1)
    return {"machine": machine_info(), "threads": int(threads), "precision": recipe.precision,
            "train_samples_per_s": statistics.median(rates), "env_steps_per_s": sim["env_steps_per_s"]}


def _planned_samples(params: Mapping[str, Any]) -> dict[str, float | None]:
    """Training samples each run of params.yaml will see (None where its budget is not in samples)."""
    from ..training.train import RUN_SECTIONS, config_from_params

    out: dict[str, float | None] = {}
    for section in RUN_SECTIONS:
        for run in dict(params.get(section) or {}):
            t = config_from_params(params, run)["trainer"]
            out[run] = None if t.get("max_steps") is None else float(t["max_steps"]) * int(t.get("batch_size", 1))
    return out


def _planned_episodes(params_file: str | os.PathLike) -> dict[str, int]:
    """Episodes each evaluation of params.yaml will roll out (its plan)."""
    from ..evaluation.commands import _apply_eval_spec
    from ..evaluation.config import EvalConfig
    from ..evaluation.plan import plan_episodes
    from ..params import load_params

    out = {}
    for name in dict(load_params(params_file).get("evals") or {}):
        args = argparse.Namespace(params=str(params_file), from_params=name, checkpoint=None, method=None,
                                  run_name=None, out=None)
        section = _apply_eval_spec(args)
        out[name] = len(plan_episodes(EvalConfig.from_params(section)))
    return out


def estimate(params_file: str | os.PathLike, here: Mapping[str, Any], reference: Mapping[str, Any],
             run_times: pd.DataFrame, committed_wall_s: float | None,
             eval_timings: Mapping[str, Mapping[str, Any]] | None = None) -> dict[str, Any]:
    """Minutes per stage kind on this machine (``here``) from the committed stage times measured
    on ``reference``'s machine (both ``measure()`` records); ``eval_timings``: the committed
    evaluations' timing records (``study.load_eval_timings``: episodes per evaluation)."""
    from ..params import load_params

    params = load_params(params_file)
    train_ratio = reference["train_samples_per_s"] / here["train_samples_per_s"]
    env_ratio = reference["env_steps_per_s"] / here["env_steps_per_s"]
    samples = _planned_samples(params)
    episodes = _planned_episodes(params_file)
    rt = run_times[run_times["stage"] != "total"]
    kinds: dict[str, float] = {}
    unknown: list[str] = []

    train = rt[rt["stage"] == "train"].set_index("name")
    policy_of = {run: cfg.get("policy", run) for s in ("runs", "plasticity_runs", "finetune_runs")
                 for run, cfg in dict(params.get(s) or {}).items()}
    # seconds per training sample of each committed run, and per policy (for runs it did not have)
    per_sample: dict[str, float] = {}
    for run, row in train.iterrows():
        summary = TRAINING / f"{run}_summary.json"
        seen = json.loads(summary.read_text()).get("samples_seen") if summary.exists() else None
        if seen:
            per_sample[run] = float(row["seconds"]) / float(seen)
    by_policy: dict[str, list[float]] = {}
    for run, s in per_sample.items():
        by_policy.setdefault(policy_of.get(run, run), []).append(s)
    train_s = 0.0
    for run, n in samples.items():
        s = per_sample.get(run) or statistics.median(by_policy.get(policy_of.get(run, run), [])
                                                     or list(per_sample.values()) or [float("nan")])
        if n is None or math.isnan(s):
            unknown.append(run)
            continue
        train_s += n * s * train_ratio
    kinds["train"] = train_s

    ev = rt[rt["stage"] == "evaluate"].set_index("name")
    counts = {name: (t or {}).get("episodes") for name, t in (eval_timings or {}).items()}
    per_episode = {name: float(r["seconds"]) / float(counts[name]) for name, r in ev.iterrows()
                   if counts.get(name)}
    typical = statistics.median(per_episode.values()) if per_episode else float("nan")
    kinds["evaluate"] = sum(n * per_episode.get(name, typical) for name, n in episodes.items()) * env_ratio

    for kind in ("collect", "augment", "search"):
        kinds[kind] = float(rt.loc[rt["stage"] == kind, "seconds"].sum()) * (train_ratio if kind == "search" else env_ratio)
    stage_sum = float(rt["seconds"].sum())
    overhead = max(0.0, (committed_wall_s or stage_sum) - stage_sum) * train_ratio
    total = sum(kinds.values()) + overhead
    return {"here": dict(here), "reference": dict(reference), "train_ratio": train_ratio, "env_ratio": env_ratio,
            "minutes": {k: v / 60 for k, v in kinds.items()}, "overhead_minutes": overhead / 60,
            "total_minutes": total / 60, "runs_without_estimate": unknown}


def committed_wall_s(path: Path = REPRO_CALLS) -> float | None:
    """The committed generation's wall clock: its ``dvc repro`` calls summed."""
    if not path.exists():
        return None
    calls = pd.read_csv(path)
    return float(calls["wall_s"].sum()) if len(calls) else None


def reference_speeds(calls: Path = REPRO_CALLS, benchmarks: Path = BENCHMARKS) -> dict[str, Any] | None:
    """The committed machine's speeds: the median over the ``make repro`` calls that recorded
    them, else the committed benchmark files (``source`` says which); None without either."""
    if calls.exists():
        rows = pd.read_csv(calls)
        if "train_samples_per_s" in rows and rows["train_samples_per_s"].notna().any():
            ok = rows.dropna(subset=["train_samples_per_s", "env_steps_per_s"])
            return {"train_samples_per_s": float(ok["train_samples_per_s"].median()),
                    "env_steps_per_s": float(ok["env_steps_per_s"].median()),
                    "cpu_kind": str(ok["cpu_kind"].iloc[-1]), "source": str(calls)}
    train = sorted(benchmarks.glob("training*.json"))
    sim = benchmarks / "sim.json"
    two = [json.loads(f.read_text()) for f in train]
    two = [r for r in two if int(r.get("threads", 0)) == 2] or two
    if not two or not sim.exists():
        return None
    return {"train_samples_per_s": statistics.median(float(r["samples_per_s"]) for r in two),
            "env_steps_per_s": float(json.loads(sim.read_text())["env_steps_per_s"]),
            "cpu_kind": str((two[0].get("machine") or {}).get("cpu_kind", "not recorded")),
            "source": f"{benchmarks}/training*.json, sim.json"}


def run_estimate(params_file: str | os.PathLike, here: Mapping[str, Any]) -> dict[str, Any]:
    """The estimate for ``here`` against the committed study, or ``{"here": here}`` alone where
    the committed stage times or the committed machine's speeds are missing."""
    reference = reference_speeds()
    if reference is None or not RUN_TIMES.exists():
        return {"here": dict(here)}
    from .study import load_eval_timings

    return estimate(params_file, here, reference, pd.read_csv(RUN_TIMES), committed_wall_s(),
                    load_eval_timings(Path("results/evaluation")))


def print_estimate(out: Mapping[str, Any]) -> None:
    here = out["here"]
    m = here["machine"]
    name = m["cpu_kind"] if m["cpu_kind"].startswith(m["cpu_model"]) else f"{m['cpu_model']} ({m['cpu_kind']})"
    print(f"this machine: {name}, {here['threads']} threads, {here['precision']}: "
          f"MT-ACT trains {here['train_samples_per_s']:.0f} samples/s, the env steps {here['env_steps_per_s']:.0f}/s")
    if "total_minutes" in out:
        parts = ", ".join(f"{k} {v:.0f}" for k, v in out["minutes"].items())
        ref = out["reference"]
        print(f"estimated study time here: ~{out['total_minutes']:.0f} min ({parts}, DVC / loading "
              f"{out['overhead_minutes']:.0f}); x{out['train_ratio']:.2f} training, x{out['env_ratio']:.2f} "
              f"rollouts against the committed machine ({ref.get('cpu_kind')}; speeds from {ref.get('source')})")
    else:
        print(f"no reference ({RUN_TIMES}, or the committed machine's speeds, missing): no estimate")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m roboagent_study.analysis.estimate", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--seconds", type=float, default=20.0, help="training benchmark length")
    parser.add_argument("--write", default=None, metavar="JSON", help="also write the estimate there")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    from ..params import load_params

    try:
        params = load_params(args.params)
        here = measure(params, args.seconds)
        out = run_estimate(args.params, here)
        if args.write:
            Path(args.write).parent.mkdir(parents=True, exist_ok=True)
            tmp = Path(args.write + ".tmp")
            tmp.write_text(json.dumps(out, indent=1, sort_keys=True) + "\n")
            os.replace(tmp, args.write)
    except (ValueError, FileNotFoundError, KeyError) as err:
        print(f"estimate: error: {err}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(out, indent=1, sort_keys=True))
    else:
        print_estimate(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
