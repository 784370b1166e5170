"""``results/benchmarks/NOTE.md`` rendered from the JSON result files beside it (issue 19).

``python -m roboagent_study.evaluation.benchmark_note results/benchmarks`` rewrites the note;
every figure in it comes from a file of that folder:

* ``training*.json``: ``python -m roboagent_study.training.benchmark --json`` runs;
* ``sim*.json``: ``python -m roboagent_study.sim.benchmark --json`` runs;
* ``eval_speed.json``: evaluations of one checkpoint with the base code and with this code,
  written by ``eval-speed`` below from the evaluations' ``timing.json``;
* ``loader.json``, ``recipe_comparison.json``: the loader alone and the side-by-side recipes.

A run file may carry ``command`` and ``load`` (``uptime`` before / after) beside the benchmark's
own output. Missing files leave their section out.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

TIMING_KEYS = ("episodes", "steps", "episode_s_total", "render_s", "policy_s", "sim_s", "elapsed_s",
               "episodes_per_min")


def _load(path: Path) -> dict[str, Any]:
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise ValueError(f"{path} is not valid JSON: {e}") from e


def _need(record: dict, keys: Sequence[str], path: Path) -> None:
    missing = [k for k in keys if k not in record]
    if missing:
        raise ValueError(f"{path} lacks {missing} (has {sorted(record)})")


def _load_avg(record: dict) -> str:
    load = record.get("load") or record.get("load_before_after") or []
    avgs = [s.split("load average:")[-1].split(",")[0].strip() for s in load if "load average:" in s]
    return " / ".join(avgs) or "n/a"


def _pct(x: float | None) -> str:
    return "n/a" if x is None else f"{100 * x:.1f}%"


def training_section(files: Sequence[Path]) -> list[str]:
    out = ["## Training (`python -m roboagent_study.training.benchmark --json`)", "",
           "The baseline is fp32, batch 8, NCHW, with torch's stock attention and dropout (the trainer",
           "as it was); the recipe is `params.yaml`'s trainer section. Both are timed in alternating",
           "rounds (medians over the rounds), each in a process of its own where the file says `isolated`.", "",
           "| file | machine | threads | recipe | baseline samples/s | recipe samples/s | ratio | GFLOP/sample | peak share (baseline / recipe) | load avg |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for f in files:
        r = _load(f)
        _need(r, ("baseline_samples_per_s", "samples_per_s", "ratio", "recipe", "threads", "flops_per_sample"), f)
        rec = r["recipe"]
        recipe = f"{rec.get('precision_resolved')}, batch {rec.get('batch_size')}" + (
            ", channels_last" if rec.get("channels_last") else "")
        machine = (r.get("machine") or {}).get("cpu_kind", "not recorded")
        out.append(f"| `{f.name}` | {machine} | {r['threads']} | {recipe} | {r['baseline_samples_per_s']:.1f} | "
                   f"{r['samples_per_s']:.1f} | **{r['ratio']:.2f}** | {r['flops_per_sample'] / 1e9:.2f} | "
                   f"{_pct(r.get('baseline_peak_fraction'))} / {_pct(r.get('recipe_peak_fraction'))} | {_load_avg(r)} |")
    for f in files:
        r = _load(f)
        if "loader_samples_per_s" in r:
            data = ", ".join(r.get("loader_data") or []) or "n/a"
            out += ["", f"Data loader alone (`{f.name}`, `--loader {data}`, in-process at the recipe's batch "
                        f"{r['recipe'].get('batch_size')}): {r['loader_samples_per_s']:.1f} samples/s, against the "
                        f"recipe's {r['samples_per_s']:.1f} in the same run."]
    r = _load(files[-1])
    if r.get("peak_definition"):
        out += ["", f"Peak: {r['peak_definition']}, clock {r.get('clock_ghz')} GHz."]
    return out + [""]


def sim_section(files: Sequence[Path]) -> list[str]:
    out = ["## Rollouts (`python -m roboagent_study.sim.benchmark --json`)", "",
           "The env (four cameras, the optimised renderer) against `mj_step` plus one stock",
           "`mujoco.Renderer` per camera on the kitchen as built, alternating rounds in one run.", "",
           "| file | env steps/s | stock steps/s | ratio | render ms/step (env / stock) | load avg |",
           "|---|---|---|---|---|---|"]
    diff = None
    for f in files:
        r = _load(f)
        _need(r, ("env_steps_per_s", "stock_steps_per_s", "ratio"), f)
        out.append(f"| `{f.name}` | {r['env_steps_per_s']:.1f} | {r['stock_steps_per_s']:.1f} | **{r['ratio']:.2f}** | "
                   f"{r.get('render_ms_per_step', float('nan')):.1f} / {r.get('stock_render_ms_per_step', float('nan')):.1f} | "
                   f"{_load_avg(r)} |")
        diff = r.get("mean_abs_pixel_diff", diff)
    if diff:
        cams = ", ".join(f"{c} {v:.4f}" for c, v in diff.items())
        out += ["", f"Mean absolute pixel difference to the stock renders of the same states (0-255): {cams}."]
    return out + [""]


def eval_speed_section(path: Path) -> list[str]:
    r = _load(path)
    _need(r, ("runs",), path)
    out = ["## Evaluation speed (`eval_speed.json`)", "", r.get("design", ""), "",
           "| run | code | episodes | elapsed s | episodes/min | episode s (sum) | render s | policy s | load avg |",
           "|---|---|---|---|---|---|---|---|---|"]
    rates: dict[str, list[float]] = {}
    for run in r["runs"]:
        _need(run, ("label", "code", *TIMING_KEYS), path)
        rates.setdefault(run["code"], []).append(run["episodes_per_min"])
        out.append(f"| {run['label']} | {run['code']} | {run['episodes']} | {run['elapsed_s']:.1f} | "
                   f"{run['episodes_per_min']:.2f} | {run['episode_s_total']:.1f} | {run['render_s']:.1f} | "
                   f"{run['policy_s']:.1f} | {_load_avg(run)} |")
    if {"before", "after"} <= set(rates):
        ratio = statistics.mean(rates["after"]) / statistics.mean(rates["before"])
        out += ["", f"Episodes per minute, after / before (means over the runs): **{ratio:.2f}x**."]
    return out + [""]


def loader_section(path: Path) -> list[str]:
    r = _load(path)
    _need(r, ("loader_samples_per_s", "batch_size"), path)
    return ["## Data loader alone (`loader.json`)", "",
            f"The RoboSet loader on `{r.get('data')}` at batch {r['batch_size']}: "
            f"{r['loader_samples_per_s']:.1f} samples/s (load {_load_avg({'load': r.get('load_before', [])})}).", ""]


def recipe_section(path: Path) -> list[str]:
    r = _load(path)
    _need(r, ("recipes",), path)
    out = [f"## {r.get('title', 'Recipe chosen by evidence')} (`{path.name}`)", "", r.get("design", ""), "",
           "| recipe | trainer | steps | samples seen | final validation loss | L1 success (95% Wilson) |",
           "|---|---|---|---|---|---|"]
    for name, rec in r["recipes"].items():
        t = rec.get("trainer", {})
        lo, hi = rec.get("l1_wilson95", [float("nan")] * 2)
        wins = round(rec["l1_success"] * rec["l1_episodes"])
        out.append(f"| {name} | {t.get('precision')}, batch {t.get('batch_size')}, lr {t.get('lr')}, "
                   f"warm-up {t.get('warmup_steps')} | {rec['steps']} | {rec['samples_seen']:,} | "
                   f"{rec['final_val_loss']:.3f} | {wins}/{rec['l1_episodes']} [{100 * lo:.1f}, {100 * hi:.1f}%] |")
    return out + ["", "The curves (`train_curve`, `val_curve`: loss against wall seconds) are in the file.", ""]


def levers_markdown(table: Mapping[str, Any]) -> list[str]:
    """The table as markdown lines (rates in %, differences in points)."""
    def pct(x):
        return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{100 * x:.1f}"

    lines = ["| variant | policy / trainer change | samples | frame-epochs | GFLOP/sample | samples/s | CPU-min | "
             f"{table['level']} success [95%] | vs {table['base']} (paired, points) |",
             "|---|---|---|---|---|---|---|---|---|"]
    base = next(v for v in table["variants"] if v["variant"] == table["base"])
    for v in table["variants"]:
        change = {k: x for k, x in v["policy"].items() if base["policy"].get(k) != x}
        change.update({k: x for k, x in v["trainer"].items()
                       if k not in ("max_steps",) and base["trainer"].get(k) != x})
        vs = "" if v["variant"] == table["base"] else (
            f"{100 * v['vs_base']:+.1f} [{100 * v['vs_base_low']:+.1f}, {100 * v['vs_base_high']:+.1f}]")
        sps = v.get("quiet_samples_per_s")
        lines.append(
            f"| {v['variant']} | {', '.join(f'{k}={x}' for k, x in change.items()) or '(base)'} | "
            f"{v['samples']:,} | {v['frame_epochs']:.2f} | "
            f"{'n/a' if not v.get('gflop_per_sample') else format(v['gflop_per_sample'], '.2f')} | "
            f"{'n/a' if not sps else f'{sps:.1f}'} | "
            f"{'n/a' if not sps else format(v['cpu_minutes'], '.1f')} | {pct(v['success'])}% "
            f"[{pct(v['ci_low'])}, {pct(v['ci_high'])}] ({v['successes']}/{v['episodes']}) | {vs} |")
    return lines


def levers_section(path: Path) -> list[str]:
    table = _load(path)
    _need(table, ("level", "base", "variants"), path)
    m = table.get("speed_machine") or {}
    return ["## Training levers side by side (`levers.json`, issue 31)", "",
            "MT-ACT on the 8 ablation tasks (`runs.abl_base`'s recipe and data: 20 demonstrations a task, x1.5 "
            "for Pick / Place, 2 augmented copies of 40% of them), one change a variant, every variant trained "
            "the same samples and evaluated on the same L1 episodes (10 a task), paired with the base "
            "(`python -m roboagent_study.analysis.levers`). GFLOP/sample is counted (the same on any machine); "
            f"samples/s is each variant's best round on {m.get('cpu_kind', 'n/a')}, {table.get('speed_threads')} "
            "threads, all variants timed in alternating rounds, one process each, on a machine shared with other "
            "work; CPU-min = samples / samples/s.", "", *levers_markdown(table), ""]


def render_note(folder: str | Path) -> str:
    """The note's Markdown from the result files in ``folder``."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"no benchmark folder {folder}")
    parts = ["# Training and rollouts at the CPU's limit (issue 19): what was measured", "",
             f"Generated by `python -m roboagent_study.evaluation.benchmark_note {folder.as_posix()}` from the",
             "JSON files of this folder; do not edit by hand. Ratios are measured within one run; absolute",
             "rates depend on the machine's load (the load average is beside each run).", ""]
    training = sorted(folder.glob("training*.json"))
    sim = sorted(folder.glob("sim*.json"))
    if training:
        parts += training_section(training)
    if (folder / "loader.json").exists():
        parts += loader_section(folder / "loader.json")
    for path in sorted(folder.glob("recipe_*.json")):
        parts += recipe_section(path)
    if sim:
        parts += sim_section(sim)
    if (folder / "eval_speed.json").exists():
        parts += eval_speed_section(folder / "eval_speed.json")
    if (folder / "levers.json").exists():
        parts += levers_section(folder / "levers.json")
    return "\n".join(parts).rstrip() + "\n"


def recipe_record(variants: Sequence[tuple[str, str | Path, str | Path]], title: str, design: str) -> dict[str, Any]:
    """A ``recipe_*.json`` from (name, training run folder, evaluation folder) triples: each run's
    trainer (``run_config.json``), steps, samples and last validation loss (``metrics.csv``), and
    the L1 success of its evaluation's ``episodes.csv`` with the 95% Wilson interval."""
    import csv

    from .metrics import wilson_interval

    recipes = {}
    for name, run, ev in variants:
        run, ev = Path(run), Path(ev)
        config = _load(run / "run_config.json")["config"]
        with open(run / "metrics.csv", newline="") as f:
            log = list(csv.DictReader(f))
        if not log:
            raise ValueError(f"{run / 'metrics.csv'} has no rows")
        val = [float(r["val_loss"]) for r in log if r.get("val_loss")]
        with open(ev / "episodes.csv", newline="") as f:
            rows = [r for r in csv.DictReader(f) if r["level"] == "L1"]
        wins = sum(int(r["success"]) for r in rows)
        recipes[name] = {"trainer": config["trainer"], "policy": config["policy"]["params"],
                         "steps": int(log[-1]["step"]), "samples_seen": int(float(log[-1]["samples"])),
                         "final_val_loss": val[-1] if val else float("nan"), "l1_episodes": len(rows),
                         "l1_success": wins / len(rows) if rows else float("nan"),
                         "l1_wilson95": list(wilson_interval(wins, len(rows)))}
    return {"title": title, "design": design, "recipes": recipes}


def eval_speed_record(runs: Sequence[tuple[str, str, str | Path]], design: str) -> dict[str, Any]:
    """``eval_speed.json`` from (label, code: "before" / "after", evaluation folder) triples, each
    folder holding the ``timing.json`` an evaluation writes (and ``load.txt``: ``uptime`` lines)."""
    out = []
    for label, code, folder in runs:
        if code not in ("before", "after"):
            raise ValueError(f"code must be 'before' or 'after', got {code!r}")
        timing_path = Path(folder) / "timing.json"
        timing = _load(timing_path)
        _need(timing, TIMING_KEYS, timing_path)
        load_path = Path(folder) / "load.txt"
        load = load_path.read_text().splitlines() if load_path.exists() else []
        out.append({"label": label, "code": code, **{k: timing[k] for k in TIMING_KEYS}, "load": load})
    return {"design": design, "runs": out}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m roboagent_study.evaluation.benchmark_note", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folder", help="results/benchmarks")
    parser.add_argument("--eval-run", nargs=3, action="append", metavar=("LABEL", "CODE", "DIR"),
                        help="first write eval_speed.json from these evaluation folders (CODE: before / after)")
    parser.add_argument("--eval-design", default="", help="what eval_speed.json's runs are (with --eval-run)")
    args = parser.parse_args(argv)
    folder = Path(args.folder)
    if args.eval_run:
        record = eval_speed_record([tuple(r) for r in args.eval_run], args.eval_design)
        (folder / "eval_speed.json").write_text(json.dumps(record, indent=1) + "\n")
    text = render_note(folder)
    tmp = folder / "NOTE.md.tmp"
    tmp.write_text(text)
    tmp.replace(folder / "NOTE.md")  # nothing half-written
    print(f"wrote {folder / 'NOTE.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
