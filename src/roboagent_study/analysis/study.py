"""The study's tables: every evaluation folder's episode rows pooled, and the aggregates behind
the paper's figures and tables (pure pandas; figures in ``study_figs``, verdicts in ``report``).

Rows are ``results/evaluation/<eval>/episodes.csv`` (``evaluation.results`` documents the
columns) with one column added, ``eval``: the folder's name. Everything here is keyed on
``eval``, and every success rate comes from ``evaluation.metrics``, with its 95% Wilson
interval. An evaluation that is missing is simply absent from a table (never an error), so the
report can say "not evaluated" and the figures draw what exists.

Deviations from the paper, and why:

- Our held-out (L3) tasks belong to no activity (the paper's L3 swaps objects within the
  activities' own tasks), so an activity's L3 success averages the held-out tasks of the skills
  the activity uses (``heldout_activities``).
- The paper's per-task table evaluates a task once per activity it appears in (Flap-Open Oven:
  80% in Heat Soup, 90% in Serve Soup); tasks are evaluated once here, so a task shared by two
  activities has one number in both.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, is_dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from ..evaluation import metrics
from ..evaluation.results import EPISODE_COLUMNS, EPISODES_CSV, read_rows
from ..sim.tasks import ACTIVITIES, ACTIVITY_TITLES, TASKS
from .config import FINAL, SWEEPS, ReportConfig

LEVELS = ("L1", "L2", "L3", "L4")
#: The levels of the paper's generalization figures (L4 has its own figure).
GEN_LEVELS = ("L1", "L2", "L3")
CONDITIONS = ("none", "blocked_1", "blocked_2", "blocked_3", "perturbed")
#: The pooled row of the robustness table: every condition but ``none``.
ANY_DISTURBANCE = "blocked_or_perturbed"
RATE_COLUMNS = ("n", "successes", "success_rate", "ci_low", "ci_high")
HEAT_SOUP_POLICIES = {"single_task": "Single-task ACT", "single_activity": "MT single-activity",
                      "universal": "MT universal"}
PLASTICITY_POLICIES = {"finetuned": "MT-ACT fine-tuned", "single_task": "Single-task (new task only)"}




# --------------------------------------------------------------------------------------
# loading
def empty_rows() -> pd.DataFrame:
    return pd.DataFrame(columns=[*EPISODE_COLUMNS, "eval"])


def load_rows(eval_root: str | os.PathLike, evals: Iterable[str] | None = None) -> pd.DataFrame:
    """Every ``<eval_root>/<eval>/episodes.csv`` pooled, with a column ``eval`` (the folder
    name). ``evals``: only these folders. Folders without rows, or missing, are left out."""
    root = Path(eval_root)
    names = sorted(p.name for p in root.iterdir() if (p / EPISODES_CSV).is_file()) if root.is_dir() else []
    if evals is not None:
        wanted = set(evals)
        names = [n for n in names if n in wanted]
    frames = [metrics.to_frame(rows).assign(eval=n) for n in names if (rows := read_rows(root / n / EPISODES_CSV))]
    if not frames:
        return empty_rows()
    return pd.concat(frames, ignore_index=True)


def read_json(path: str | os.PathLike) -> Any:
    """The JSON file at ``path``, or None where there is none."""
    path = Path(path)
    if not path.is_file():
        return None
    return json.loads(path.read_text())


#: Where the stages' times are, beside the results folders (``data.files.TIMINGS_DIR``): no stage
#: depends on them, so the readers below find them from the results folder they are given.
TIMINGS_DIR = "timings"


def _timings_dir(results_sub: str | os.PathLike, timings_dir: str | os.PathLike | None) -> Path:
    """``timings_dir``, else ``<results>/timings`` beside ``results_sub`` (``results/training``)."""
    return Path(timings_dir) if timings_dir is not None else Path(results_sub).parent / TIMINGS_DIR


def load_eval_timings(eval_root: str | os.PathLike, timings_dir: str | os.PathLike | None = None) -> dict[str, dict]:
    """eval -> where its time went (``elapsed_s``, ``episodes_per_min``, ...): the eval stage's
    ``<timings_dir>/eval_<eval>.json`` (default ``timings/`` beside ``eval_root``), else the
    ``timing.json`` of its folder (an evaluation by hand, or of older code), where present."""
    root, times = Path(eval_root), _timings_dir(eval_root, timings_dir)
    names = {p.name for p in root.iterdir() if p.is_dir()} if root.is_dir() else set()
    names |= {p.stem[len("eval_"):] for p in times.glob("eval_*.json")} if times.is_dir() else set()
    out = {}
    for name in sorted(names):
        t = read_json(times / f"eval_{name}.json")
        if t is None:
            t = read_json(root / name / "timing.json")
        if t is not None:
            out[name] = t
    return out


#: The budget snapshot's place (``budget.pt`` of a run that trains past its budget), from ``<run>_run.json``.
BUDGET_SNAPSHOT_COLUMNS = {"budget_samples": "samples", "budget_steps": "step", "budget_epochs_seen": "epochs_seen",
                           "budget_trajectory_epochs": "trajectory_epochs", "budget_wall_s": "wall_s"}


def training_times(training_dir: str | os.PathLike, timings_dir: str | os.PathLike | None = None) -> pd.DataFrame:
    """One row per ``<run>_metrics.csv`` of ``training_dir``: optimizer steps, epochs begun,
    training samples seen, frame-epochs seen (``epochs_seen``: samples / training samples) and
    trajectory-epochs (samples / training trajectories, the paper's epochs; NaN for metrics
    written before the trainer logged them), wall seconds and the best validation loss; from the
    run's record (``<run>_run.json``, where there is one) the CPU, threads and precision it
    trained with and where its ``budget.pt`` was taken (``BUDGET_SNAPSHOT_COLUMNS``; NaN without one).
    The wall seconds (the run's, resumed segments included, and at its ``budget.pt``) come from
    the run's times, ``<timings_dir>/train_<run>.json`` (``training.summary.run_timing``; default
    ``timings/`` beside ``training_dir``), else from a ``wall_s`` column of an older curve."""
    cols = ["run", "steps", "epochs", "samples", "epochs_seen", "trajectory_epochs", "wall_s", "best_val_loss",
            "cpu_kind", "num_threads", "precision", *BUDGET_SNAPSHOT_COLUMNS]
    recs = []
    root = Path(training_dir)
    for f in sorted(root.glob("*_metrics.csv")) if root.is_dir() else []:
        m = pd.read_csv(f)
        if m.empty:
            continue
        val = m["val_loss"].dropna() if "val_loss" in m else pd.Series(dtype=float)

        def top(col: str) -> float:
            return float(m[col].max()) if col in m and m[col].notna().any() else float("nan")

        run = f.name[: -len("_metrics.csv")]
        record = read_json(root / f"{run}_run.json") or {}
        timing = read_json(_timings_dir(root, timings_dir) / f"train_{run}.json") or {}
        budget = dict((record.get("snapshots") or {}).get("budget.pt") or {})
        if ((timing.get("snapshots") or {}).get("budget.pt") or {}).get("wall_s") is not None:
            budget["wall_s"] = timing["snapshots"]["budget.pt"]["wall_s"]
        wall = float(timing["wall_s"]) if timing.get("wall_s") is not None else top("wall_s")
        recs.append({"run": run, "steps": int(m["step"].max()),
                     "epochs": int(m["epoch"].max()) + 1 if "epoch" in m else None,
                     "samples": top("samples"), "epochs_seen": top("epochs_seen"),
                     "trajectory_epochs": top("trajectory_epochs"), "wall_s": wall,
                     "best_val_loss": float(val.min()) if len(val) else float("nan"),
                     "cpu_kind": (record.get("machine") or {}).get("cpu_kind"),
                     "num_threads": record.get("num_threads"), "precision": record.get("precision"),
                     **{c: float(budget[k]) if budget.get(k) is not None else float("nan")
                        for c, k in BUDGET_SNAPSHOT_COLUMNS.items()}})
    return pd.DataFrame(recs, columns=cols)


def training_curves(training_dir: str | os.PathLike) -> dict[str, pd.DataFrame]:
    """run -> its curve (``<run>_metrics.csv`` of ``training_dir``), runs sorted by name."""
    root = Path(training_dir)
    files = sorted(root.glob("*_metrics.csv")) if root.is_dir() else []
    return {f.name[: -len("_metrics.csv")]: pd.read_csv(f) for f in files}


BUDGET_COLUMNS = ["group", "run", "compared_in", "measure", "budget", "checkpoint", "samples", "epochs",
                  "trajectory_epochs", "steps", "wall_s", "unequal"]
#: Relative spread of the measure held equal above which a group's budget is flagged unequal.
BUDGET_TOLERANCE = 0.02
#: The measured column of each budget measure (``training.train.BUDGET_MEASURES``).
_MEASURED = {"samples": "samples", "epochs": "epochs", "trajectory_epochs": "trajectory_epochs",
             "minutes": "wall_s"}


def compared_runs(params: Mapping[str, Any]) -> dict[str, list[str]]:
    """The report's comparison groups (params.yaml ``report``: the main comparison, each
    ablation, Heat Soup, plasticity) -> the training runs they compare (``evals.<eval>.run``)."""
    rep, evals = dict(params.get("report") or {}), dict(params.get("evals") or {})

    def runs(names) -> list[str]:
        return sorted({r for e in names if e and (r := (evals.get(e) or {}).get("run"))})

    hs, pl = dict(rep.get("heat_soup") or {}), dict(rep.get("plasticity") or {})
    groups = {"main": runs(rep.get("main") or {})}
    groups.update({f"ablation {k}": runs(dict(v).values()) for k, v in dict(rep.get("ablations") or {}).items()})
    groups["heat soup"] = runs([*(hs.get("single_task") or []), hs.get("single_activity")])
    groups["plasticity"] = runs([pl.get("finetuned"), pl.get("single_task")])
    return {g: r for g, r in groups.items() if r}


def budget_table(params: Mapping[str, Any], training: pd.DataFrame) -> pd.DataFrame:
    """One row per training run that names a ``budget`` (params.yaml ``runs`` / ``plasticity_runs``
    / ``finetune_runs``) or that a comparison of the report compares (``compared_runs``), grouped
    by its budget (``(none)`` without one): the budget and what the run measured (samples seen,
    frame-epochs and trajectory-epochs seen, optimizer steps, wall seconds; for metrics that
    predate the samples column, samples = steps x the run's batch size). A run that trains past
    its budget (``train_to``) is counted at its ``budget.pt`` (``checkpoint``), the weights its
    group's comparisons evaluate; ``final`` is the run's end. ``unequal`` flags a group whose runs
    differ by more than ``BUDGET_TOLERANCE`` in the measure held equal, and every run of a
    comparison whose runs do not all name the same budget."""
    from ..training.train import RUN_SECTIONS, budget_of

    specs = {run: dict(spec or {}) for section in RUN_SECTIONS for run, spec in dict(params.get(section) or {}).items()}
    compared = compared_runs(params)
    where = {r: [g for g, rs in compared.items() if r in rs] for r in specs}
    recs = []
    measured = training.set_index("run") if len(training) else pd.DataFrame()
    for run, spec in specs.items():
        if spec.get("budget") is None and not where[run]:
            continue
        measure, value = budget_of(str(spec["budget"]), params.get("budgets")) if spec.get("budget") else ("-", None)
        m = measured.loc[run] if run in measured.index else None
        get = (lambda c, m=m: float(m[c]) if m is not None and c in m and pd.notna(m[c]) else float("nan"))
        checkpoint = "final"
        if spec.get("train_to") is not None and spec.get("budget"):  # counted where budget.pt was kept
            checkpoint = "budget.pt"
            get = (lambda c, m=m: float(m[f"budget_{c}"]) if m is not None and f"budget_{c}" in m
                   and pd.notna(m[f"budget_{c}"]) else float("nan"))
        samples = get("samples")
        if math.isnan(samples) and not math.isnan(get("steps")):  # metrics from before the trainer logged samples
            from ..training.train import config_from_params

            samples = get("steps") * int(config_from_params(params, run)["trainer"].get("batch_size", 1))
        recs.append({"group": str(spec.get("budget") or "(none)"), "run": run, "compared_in": "; ".join(where[run]),
                     "measure": measure, "budget": "-" if value is None else f"{value:g}", "checkpoint": checkpoint,
                     "samples": samples, "epochs": get("epochs_seen"), "trajectory_epochs": get("trajectory_epochs"),
                     "steps": get("steps"), "wall_s": get("wall_s"), "unequal": False})
    out = pd.DataFrame(recs, columns=BUDGET_COLUMNS)
    for group, idx in out.groupby("group").groups.items():
        sub = out.loc[idx]
        if group == "(none)":
            continue
        x = sub[_MEASURED[sub["measure"].iloc[0]]].dropna()
        out.loc[idx, "unequal"] = bool(len(x) > 1 and (x.max() - x.min()) > BUDGET_TOLERANCE * x.max())
    for runs in compared.values():
        if len({specs.get(r, {}).get("budget") for r in runs} | ({None} if set(runs) - set(specs) else set())) > 1 \
                or any(specs.get(r, {}).get("budget") is None for r in runs):
            out.loc[out["run"].isin(runs), "unequal"] = True
    return out


def stage_times(training: pd.DataFrame, eval_timings: Mapping[str, Mapping], augment_metrics: Mapping | None = None,
                collect_summary: Mapping | None = None, extra: Sequence[Mapping[str, Any]] = ()) -> pd.DataFrame:
    """Run time per stage (seconds), with a total row: demonstration collection (the collect
    stage's ``timings/collect.json``: ``wall_s_now``), augmentation (the augmentation's
    ``timing.json``: ``dataset_run.seconds``), each training run (``wall_s``), each evaluation (``elapsed_s``) and
    ``extra`` records (``stage``, ``name``, ``seconds``, ``note``: e.g. ``plasticity_times``)."""
    recs = _collect_record(collect_summary, "demonstrations",
                           "the last collect call (units already on disk are not re-timed)")
    run = (augment_metrics or {}).get("dataset_run") or {}
    if run.get("seconds") is not None:
        recs.append({"stage": "augment", "name": "dataset", "seconds": float(run["seconds"]),
                     "note": f"{run.get('frames', '?')} augmented frames"})
    for r in training.itertuples():
        recs.append({"stage": "train", "name": r.run, "seconds": float(r.wall_s), "note": f"{r.steps} steps"})
    for name, t in eval_timings.items():
        if t.get("elapsed_s") is None:
            continue
        rate = t.get("episodes_per_min")
        note = f"{t.get('episodes', '?')} episodes" + (f", {rate:.1f}/min" if rate else "")
        recs.append({"stage": "evaluate", "name": name, "seconds": float(t["elapsed_s"]), "note": note})
    recs += [dict(r) for r in extra]
    out = pd.DataFrame(recs, columns=["stage", "name", "seconds", "note"])
    total = {"stage": "total", "name": "", "seconds": float(out["seconds"].sum()) if len(out) else 0.0,
             "note": "sum of the stages above"}
    return pd.concat([out, pd.DataFrame([total])], ignore_index=True)


def _collect_record(collect_summary: Mapping | None, name: str, note: str) -> list[dict[str, Any]]:
    """The ``stage_times`` record of a collect call (its timing file's ``wall_s_now``), if timed."""
    if not collect_summary or collect_summary.get("wall_s_now") is None:
        return []
    return [{"stage": "collect", "name": name, "seconds": float(collect_summary["wall_s_now"]), "note": note}]


def plasticity_times(collect_summary: Mapping | None, augment_log: Sequence[Mapping] | None) -> list[dict[str, Any]]:
    """``stage_times`` records of the new task's data: its collection (``timings/collect_plasticity.json``)
    and augmentation (``timings/augment_plasticity.json``: one entry per augment call; the calls add up)."""
    recs = _collect_record(collect_summary, "plasticity task",
                           f"{(collect_summary or {}).get('units_written_now', '?')} units written in the last call")
    if augment_log:
        recs.append({"stage": "augment", "name": "plasticity task",
                     "seconds": float(sum(float(e.get("seconds", 0.0)) for e in augment_log)),
                     "note": f"{sum(int(e.get('frames', 0)) for e in augment_log)} augmented frames"})
    return recs


SEARCH_COLUMNS = ["search", "policy", "grid", "points", "steps_per_point", "best", "best_val_loss", "used",
                  "used_val_loss", "used_is_best", "wall_s"]


def _point_label(values: Mapping[str, Any]) -> str:
    """``{"policy.n_bins": 64, "trainer.lr": 0.001}`` -> ``n_bins=64, lr=0.001``."""
    return ", ".join(f"{k.split('.', 1)[1]}={v}" for k, v in values.items())


def search_table(search_dir: str | os.PathLike, timings_dir: str | os.PathLike | None = None) -> pd.DataFrame:
    """One row per hyper-parameter search (``<search>.json`` + ``<search>.csv`` of
    ``training.search``): the grid, the point with the lowest validation loss, the point the
    study's run uses and its loss, and the search's training time (``<timings_dir>/search_<search>.json``,
    default ``timings/`` beside ``search_dir``; else a ``wall_s`` column of an older ``<search>.csv``)."""
    root = Path(search_dir)
    recs = []
    for f in sorted(root.glob("*.json")) if root.is_dir() else []:
        s = json.loads(f.read_text())
        rows = pd.read_csv(f.with_suffix(".csv")) if f.with_suffix(".csv").is_file() else pd.DataFrame()
        timing = read_json(_timings_dir(root, timings_dir) / f"search_{f.stem}.json") or {}
        if timing.get("wall_s") is not None:
            rows = pd.DataFrame({"wall_s": [float(timing["wall_s"])]})
        recs.append({"search": s["search"], "policy": s["policy"],
                     "grid": "; ".join(f"{k.split('.', 1)[1]}: {'/'.join(map(str, v))}" for k, v in s["grid"].items()),
                     "points": s["points"], "steps_per_point": (s.get("trainer") or {}).get("max_steps"),
                     "best": _point_label(s["best"]), "best_val_loss": s["best_val_loss"], "used": _point_label(s["used"]),
                     "used_val_loss": s.get("used_val_loss"), "used_is_best": bool(s["used_is_best"]),
                     "wall_s": float(rows["wall_s"].sum()) if "wall_s" in rows else float("nan")})
    return pd.DataFrame(recs, columns=SEARCH_COLUMNS)


def search_times(table: pd.DataFrame) -> list[dict[str, Any]]:
    """``stage_times`` records of the searches (their runs' training time)."""
    return [{"stage": "search", "name": r.search, "seconds": float(r.wall_s), "note": f"{r.points} runs"}
            for r in table.itertuples() if pd.notna(r.wall_s)]


# --------------------------------------------------------------------------------------
# helpers
def _empty(columns: Sequence[str]) -> pd.DataFrame:
    return pd.DataFrame(columns=list(columns))


def select_rows(rows: pd.DataFrame, evals: Iterable[str] | None = None, levels: Iterable[str] | None = None,
            condition: str | None = "none", kind: str | None = "task") -> pd.DataFrame:
    df = rows
    if evals is not None:
        df = df[df["eval"].isin(list(evals))]
    if levels is not None:
        df = df[df["level"].isin(list(levels))]
    if condition is not None:
        df = df[df["condition"] == condition]
    if kind is not None:
        df = df[df["kind"] == kind]
    return df


def _order(df: pd.DataFrame, orders: Mapping[str, Sequence]) -> pd.DataFrame:
    """Rows sorted by the given column orders (values not listed go last, in their order)."""
    if df.empty:
        return df.reset_index(drop=True)
    keys = []
    for col, order in orders.items():
        rank = {v: i for i, v in enumerate(order)}
        keys.append(df[col].map(lambda v, r=rank: r.get(v, len(r))))
    key = pd.concat(keys, axis=1)
    key.columns = [f"_k{i}" for i in range(len(keys))]
    out = pd.concat([df, key], axis=1).sort_values(list(key.columns), kind="stable")
    return out.drop(columns=list(key.columns)).reset_index(drop=True)


def _task_counts(df: pd.DataFrame, by: Sequence[str]) -> pd.DataFrame:
    return df.groupby(list(by), sort=False)["task"].nunique().rename("tasks").reset_index()


def pooled_rate(table: pd.DataFrame) -> dict[str, float]:
    """One rate of several rate rows pooled (their successes and episodes summed), Wilson interval."""
    n, s = int(table["n"].sum()) if len(table) else 0, int(table["successes"].sum()) if len(table) else 0
    lo, hi = metrics.wilson_interval(s, n)
    return {"n": n, "successes": s, "success_rate": s / n if n else float("nan"), "ci_low": lo, "ci_high": hi}


def heldout_activities(task: str) -> tuple[str, ...]:
    """The activities a task counts in: its own; for a held-out task (in none), every activity
    that uses its skill (the module docstring says why)."""
    t = TASKS.get(task)
    if t is None:
        return ()
    if t.activities or t.split != "L3":
        return t.activities
    return tuple(a for a, names in ACTIVITIES.items() if any(TASKS[n].skill == t.skill for n in names))


def level_rates(rows: pd.DataFrame, evals: Sequence[str], levels: Sequence[str] = LEVELS,
                condition: str = "none") -> pd.DataFrame:
    """Success per (eval, level) over the task episodes of one condition, with the number of
    distinct tasks pooled (``metrics.level_table``)."""
    cols = ["eval", "level", "tasks", *RATE_COLUMNS]
    df = select_rows(rows, evals, levels, condition)
    if df.empty:
        return _empty(cols)
    t = metrics.level_table(df, by=("eval", "level")).merge(_task_counts(df, ("eval", "level")), on=["eval", "level"])
    return _order(t[cols], {"eval": list(evals), "level": list(levels)})


# --------------------------------------------------------------------------------------
# the study's tables
def main_by_level(rows: pd.DataFrame, cfg: ReportConfig) -> pd.DataFrame:
    """Each main method's success at L1-L4 (paper: L1 comparison, L1/L2/L3 bars, L4 bars)."""
    t = level_rates(rows, list(cfg.main), LEVELS)
    cols = ["eval", "label", *t.columns[1:]]
    return t.assign(label=[cfg.label(e) for e in t["eval"]])[cols]


def l4_by_task(rows: pd.DataFrame, cfg: ReportConfig) -> pd.DataFrame:
    """Each main method's success on each of the L4 (new kitchen) tasks."""
    cols = ["eval", "label", "task", *RATE_COLUMNS]
    df = select_rows(rows, list(cfg.main), ["L4"])
    if df.empty:
        return _empty(cols)
    t = metrics.task_table(df, by=("eval",))
    t["label"] = [cfg.label(e) for e in t["eval"]]
    return _order(t[cols], {"eval": list(cfg.main)})


def activity_by_level(rows: pd.DataFrame, cfg: ReportConfig) -> pd.DataFrame:
    """Per activity, each main method's success at L1/L2/L3 over the activity's tasks
    (``metrics.activity_task_table``; held-out tasks count by ``heldout_activities``)."""
    cols = ["eval", "label", "activity", "title", "level", "tasks", *RATE_COLUMNS]
    df = select_rows(rows, list(cfg.main), GEN_LEVELS).copy()
    if df.empty:
        return _empty(cols)
    missing = df["activity"] == ""
    df.loc[missing, "activity"] = [";".join(heldout_activities(t)) for t in df.loc[missing, "task"]]
    df = df[df["activity"] != ""]
    if df.empty:
        return _empty(cols)
    t = metrics.activity_task_table(df, by=("eval", "level"))
    exploded = df.assign(activity=df["activity"].str.split(";")).explode("activity")
    t = t.merge(_task_counts(exploded, ("eval", "level", "activity")), on=["eval", "level", "activity"])
    t["label"] = [cfg.label(e) for e in t["eval"]]
    t["title"] = [ACTIVITY_TITLES.get(a, a) for a in t["activity"]]
    return _order(t[cols], {"activity": list(ACTIVITIES), "eval": list(cfg.main), "level": GEN_LEVELS})


def ablation_table(rows: pd.DataFrame, cfg: ReportConfig) -> pd.DataFrame:
    """Each ablation's variants at every level they were evaluated at."""
    cols = ["ablation", "variant", "eval", "level", "tasks", *RATE_COLUMNS]
    parts = [level_rates(rows, [ev], LEVELS).assign(ablation=name, variant=variant)
             for name, variants in cfg.ablations.items() for variant, ev in variants.items()]
    parts = [p for p in parts if len(p)]
    if not parts:
        return _empty(cols)
    return pd.concat(parts, ignore_index=True)[cols]


def robustness_table(rows: pd.DataFrame, cfg: ReportConfig) -> pd.DataFrame:
    """The robustness eval's success per condition (``metrics.condition_table``), plus a row
    pooling every blocked-camera and perturbed episode (the paper's "about 70%")."""
    cols = ["eval", "condition", *RATE_COLUMNS]
    if not cfg.robustness:
        return _empty(cols)
    df = select_rows(rows, [cfg.robustness], condition=None)
    if df.empty:
        return _empty(cols)
    t = _order(metrics.condition_table(df, by=("eval", "condition"))[cols], {"condition": CONDITIONS})
    disturbed = t[t["condition"] != "none"]
    if len(disturbed):
        pooled = {"eval": cfg.robustness, "condition": ANY_DISTURBANCE, **pooled_rate(disturbed)}
        t = pd.concat([t, pd.DataFrame([pooled])], ignore_index=True)
    return t


def plasticity_new_task(rows: pd.DataFrame, cfg: ReportConfig) -> pd.DataFrame:
    """The new task at L1/L2/L3: the fine-tuned universal policy vs the single-task policy."""
    cols = ["policy", "label", "eval", "task", "level", "tasks", *RATE_COLUMNS]
    task = cfg.plasticity.get("new_task")
    parts = []
    for role in ("finetuned", "single_task"):
        ev = cfg.plasticity.get(role)
        if not ev or not task:
            continue
        df = select_rows(rows, [ev], GEN_LEVELS)
        t = level_rates(df[df["task"] == task], [ev], GEN_LEVELS)
        if len(t):
            parts.append(t.assign(policy=role, label=PLASTICITY_POLICIES[role], task=task))
    if not parts:
        return _empty(cols)
    return pd.concat(parts, ignore_index=True)[cols]


def plasticity_original(rows: pd.DataFrame, cfg: ReportConfig) -> pd.DataFrame:
    """The original training tasks before and after fine-tuning (``original_before`` /
    ``original_after``), per level, on the episodes both evaluated (same task, level, seed)."""
    cols = ["when", "eval", "level", "tasks", *RATE_COLUMNS]
    roles = [(w, cfg.plasticity.get(r)) for w, r in (("before", "original_before"), ("after", "original_after"))]
    roles = [(w, ev) for w, ev in roles if ev]
    df = select_rows(rows, [ev for _, ev in roles], LEVELS)
    if len(roles) == 2 and len(df):
        key = ["task", "level", "seed"]
        common = df[df["eval"] == roles[0][1]][key].merge(df[df["eval"] == roles[1][1]][key]).drop_duplicates()
        df = df.merge(common, on=key)
    parts = [level_rates(df, [ev], LEVELS).assign(when=w) for w, ev in roles]
    parts = [p for p in parts if len(p)]
    if not parts:
        return _empty(cols)
    return pd.concat(parts, ignore_index=True)[cols]


def skill_by_level(rows: pd.DataFrame, cfg: ReportConfig) -> pd.DataFrame:
    """Each main method's success per skill (its tasks' episodes pooled) at every level."""
    cols = ["eval", "label", "level", "skill", "tasks", *RATE_COLUMNS]
    df = select_rows(rows, list(cfg.main), LEVELS)
    if df.empty:
        return _empty(cols)
    by = ("eval", "level", "skill")
    t = metrics.level_table(df, by=by).merge(_task_counts(df, by), on=list(by))
    t["label"] = [cfg.label(e) for e in t["eval"]]
    skills = list(dict.fromkeys(TASKS[n].skill for n in TASKS))
    return _order(t[cols], {"eval": list(cfg.main), "level": LEVELS, "skill": skills})


def _activity_rates(rows: pd.DataFrame, evals: Sequence[str]) -> pd.DataFrame:
    cols = ["eval", "level", "condition", "activity", "title", *RATE_COLUMNS, "mean_tasks_completed", "n_tasks",
            "progress"]
    df = select_rows(rows, evals, condition=None, kind="activity")
    if df.empty:
        return _empty(cols)
    t = metrics.activity_table(df, by=("eval", "level", "condition"))
    t["title"] = [ACTIVITY_TITLES.get(a, a) for a in t["activity"]]
    t["progress"] = t["mean_tasks_completed"] / t["n_tasks"]
    return _order(t[cols], {"eval": list(evals), "condition": CONDITIONS, "activity": list(ACTIVITIES)})


def plasticity_activities(rows: pd.DataFrame, cfg: ReportConfig) -> pd.DataFrame:
    """The 6 activities, played whole, before and after fine-tuning on the new task: full
    success (Wilson) and progress (mean tasks completed / tasks of the activity)."""
    parts = []
    for role, when in (("activities_before", "before"), ("activities_after", "after")):
        ev = cfg.plasticity.get(role)
        if ev:
            t = _activity_rates(rows, [ev])
            t = t[t["condition"] == "none"]
            if len(t):
                parts.append(t.assign(when=when))
    cols = ["when", *_activity_rates(empty_rows(), []).columns]
    if not parts:
        return _empty(cols)
    return pd.concat(parts, ignore_index=True)[cols]


def heat_soup_table(rows: pd.DataFrame, cfg: ReportConfig, level: str = "L1") -> pd.DataFrame:
    """Heat Soup per task: single-task ACT (each eval of ``single_task`` holds its own task),
    the single-activity multi-task policy and the universal policy (paper's appendix figure)."""
    cols = ["task", "policy", "label", "eval", "level", *RATE_COLUMNS]
    tasks = list(ACTIVITIES["heat_soup"])
    role_evals = [("single_task", ev) for ev in cfg.heat_soup.get("single_task", [])]
    role_evals += [(r, cfg.heat_soup[r]) for r in ("single_activity", "universal") if cfg.heat_soup.get(r)]
    df = select_rows(rows, [ev for _, ev in role_evals], [level])
    df = df[df["task"].isin(tasks)]
    if df.empty:
        return _empty(cols)
    t = metrics.task_table(df, by=("eval", "level"))
    parts = [t[t["eval"] == ev].assign(policy=role, label=HEAT_SOUP_POLICIES[role]) for role, ev in role_evals]
    t = pd.concat(parts, ignore_index=True)
    return _order(t[cols], {"task": tasks, "policy": list(HEAT_SOUP_POLICIES)})


def universal_per_task(rows: pd.DataFrame, cfg: ReportConfig, paper_table: Mapping[str, Mapping[str, float]],
                       level: str = "L1") -> pd.DataFrame:
    """The universal policy's L1 success on every task of every activity, beside the paper's
    per-task table (``paper_numbers.yaml`` ``universal_per_task``, percent). The paper's task
    names are matched to ours by their position in ``ACTIVITIES`` (the same order)."""
    ev = cfg.roles["universal"]
    df = select_rows(rows, [ev], [level])
    rates = metrics.task_table(df, by=("eval",)).set_index("task") if len(df) else pd.DataFrame()
    recs = []
    for activity, names in ACTIVITIES.items():
        title = ACTIVITY_TITLES[activity]
        paper = list((paper_table or {}).get(title, {}).items())
        if paper and len(paper) != len(names):
            raise ValueError(f"the paper lists {len(paper)} tasks for {title}, ACTIVITIES has {len(names)}: {names}")
        for step, task in enumerate(names, 1):
            paper_name, paper_pct = paper[step - 1] if paper else ("", float("nan"))
            rec = {"activity": activity, "title": title, "step": step, "task": task, "paper_name": paper_name,
                   "paper_success": float(paper_pct) / 100.0, "eval": ev, "n": 0, "successes": 0,
                   "success_rate": float("nan"), "ci_low": float("nan"), "ci_high": float("nan")}
            if task in rates.index:
                r = rates.loc[task]
                rec.update({c: r[c] for c in RATE_COLUMNS})
            rec["paper_in_ci"] = (bool(rec["ci_low"] <= rec["paper_success"] <= rec["ci_high"])
                                  if rec["n"] and not math.isnan(rec["paper_success"]) else None)
            recs.append(rec)
    return pd.DataFrame(recs)




def _run_row(rows: pd.DataFrame, ev: str, training: pd.DataFrame | None) -> pd.Series | None:
    """The training table's row of the run ``ev`` evaluated (None unless exactly one)."""
    runs = set(rows.loc[rows["eval"] == ev, "run"]) if len(rows) else set()
    t = training[training["run"].isin(runs)] if training is not None and len(training) else pd.DataFrame()
    return t.iloc[0] if len(t) == 1 else None


def _sweep_value(rows: pd.DataFrame, ev: str, key: str, training: pd.DataFrame | None) -> float:
    if key != FINAL:
        return float(key)
    run = _run_row(rows, ev, training)
    return float(run["samples"]) if run is not None else float("nan")


def _sweep_minutes(rows: pd.DataFrame, ev: str, samples: float, training: pd.DataFrame | None) -> float:
    """Minutes the run had trained when it had seen ``samples``: its measured seconds per sample."""
    run = _run_row(rows, ev, training)
    if run is None or not run["samples"] or math.isnan(float(run["wall_s"])):
        return float("nan")
    return samples * float(run["wall_s"]) / float(run["samples"]) / 60


def sweep_table(rows: pd.DataFrame, cfg: ReportConfig, name: str, level: str = "L1",
                training: pd.DataFrame | None = None) -> pd.DataFrame:
    """Success at ``level`` against a swept value (``SWEEPS``: training samples, data size). The
    training sweep's key ``final`` takes the run's samples from ``training`` (NaN if absent), and
    its ``minutes`` column the run's measured minutes at each point."""
    cols = ["sweep", "value", "minutes", "eval", "level", "tasks", *RATE_COLUMNS]
    sweep = getattr(cfg, name)
    parts = []
    for v, ev in sweep.items():
        value = _sweep_value(rows, ev, v, training)
        minutes = _sweep_minutes(rows, ev, value, training) if name == "training_time" else float("nan")
        parts.append(level_rates(rows, [ev], [level]).assign(sweep=SWEEPS[name], value=value, minutes=minutes))
    parts = [p for p in parts if len(p)]
    if not parts:
        return _empty(cols)
    return pd.concat(parts, ignore_index=True)[cols].sort_values("value", kind="stable").reset_index(drop=True)


DOUBLING_COLUMNS = ("from_samples", "to_samples", "from_min", "to_min", "ratio", "from_eval", "to_eval", "episodes",
                    "from_rate", "to_rate", "gain", "ci_low", "ci_high")


def training_doublings(rows: pd.DataFrame, cfg: ReportConfig, training: pd.DataFrame | None = None,
                       level: str = "L1") -> pd.DataFrame:
    """What more training bought: for each step of the training sweep (one run's weights at
    increasing samples seen), the change of ``level`` success from one point to the next, paired
    on the episodes both evaluated, with Newcombe's 95% interval (``stats.difference``); ``ratio``
    is the step's factor of training compute (samples). The last row (e.g. half the run -> the
    whole run, a doubling) is the measured basis for what the next doubling would buy."""
    from .stats import difference

    sweep = sweep_table(rows, cfg, "training_time", level=level, training=training)
    sweep = sweep[sweep["value"].notna()].sort_values("value", kind="stable").reset_index(drop=True)
    at = rows[rows["level"] == level] if len(rows) else rows
    recs = []
    for a, b in zip(sweep.itertuples(), sweep.iloc[1:].itertuples()):
        d = difference(at[at["eval"] == b.eval], at[at["eval"] == a.eval])
        if d is None:
            continue
        recs.append({"from_samples": a.value, "to_samples": b.value, "from_min": a.minutes, "to_min": b.minutes,
                     "ratio": b.value / a.value if a.value else float("nan"),
                     "from_eval": a.eval, "to_eval": b.eval, "episodes": d.a.n, "from_rate": d.b.rate,
                     "to_rate": d.a.rate, "gain": d.diff, "ci_low": d.lo, "ci_high": d.hi})
    return pd.DataFrame(recs, columns=list(DOUBLING_COLUMNS))


def seed_table(rows: pd.DataFrame, cfg: ReportConfig) -> pd.DataFrame:
    """Per eval with other training seeds (``cfg.seeds``) and level: every seed's success rate on
    the same episodes, and their spread (``stats.seed_spread``)."""
    from .stats import seed_spread

    cols = ["eval", "level", "seeds", "rates", "spread"]
    recs = []
    for ev, others in getattr(cfg, "seeds", {}).items():
        t = level_rates(rows, [ev, *others], LEVELS)
        for level in LEVELS:
            sub = t[t["level"] == level]
            if len(sub) < 2:
                continue
            rates = [float(r) for r in sub["success_rate"]]
            recs.append({"eval": ev, "level": level, "seeds": len(sub),
                         "rates": " / ".join(f"{100 * r:.0f}%" for r in rates), "spread": seed_spread(rates)})
    return pd.DataFrame(recs, columns=cols)


def whole_activities(rows: pd.DataFrame) -> pd.DataFrame:
    """Every eval's whole-activity episodes (beyond the paper, which evaluates tasks one at a
    time): full success and progress per activity, level and condition."""
    evals = list(pd.unique(rows.loc[rows["kind"] == "activity", "eval"])) if len(rows) else []
    return _activity_rates(rows, evals)


def activity_progress(rows: pd.DataFrame) -> pd.DataFrame:
    """Whole-activity episodes: the share that got through the first k tasks, k = 1..n."""
    df = select_rows(rows, condition=None, kind="activity")
    cols = ["eval", "level", "condition", "activity", "tasks", *RATE_COLUMNS]
    if df.empty:
        return _empty(cols)
    return metrics.activity_progress_table(df, by=("eval", "level", "condition"))[cols]


def evaluation_inventory(rows: pd.DataFrame, cfg: ReportConfig) -> pd.DataFrame:
    """Every eval the report reads (what it is used for) and what was found of it: episodes,
    levels, conditions; ``found`` False means its part of the report is "not evaluated"."""
    uses: dict[str, list[str]] = {}

    def use(ev: str | None, what: str) -> None:
        if ev:
            uses.setdefault(ev, []).append(what)

    for ev, label in cfg.main.items():
        use(ev, f"main: {label}")
    for name, variants in cfg.ablations.items():
        for variant, ev in variants.items():
            use(ev, f"ablation {name}={variant}")
    use(cfg.robustness, "robustness")
    use(cfg.activities, "whole activities")
    for key in ("finetuned", "single_task", "activities_before", "activities_after", "original_before",
                "original_after"):
        use(cfg.plasticity.get(key), f"plasticity {key}")
    for ev, others in getattr(cfg, "seeds", {}).items():
        for other in others:
            use(other, f"another training seed of {ev}")
    for name in SWEEPS:
        for value, ev in getattr(cfg, name).items():
            use(ev, f"{name} {value}")
    for ev in cfg.heat_soup.get("single_task", []):
        use(ev, "heat soup single-task")
    for key in ("single_activity", "universal"):
        use(cfg.heat_soup.get(key), f"heat soup {key}")
    found = set(rows["eval"]) if len(rows) else set()
    for ev in sorted(found - set(uses)):
        use(ev, "(not in the report section)")
    recs = []
    for ev, what in uses.items():
        sub = rows[rows["eval"] == ev] if ev in found else rows.iloc[:0]
        recs.append({"eval": f"{ev} (stale)" if ev in cfg.stale else ev, "used_for": "; ".join(what),
                     "found": ev in found, "episodes": len(sub),
                     "levels": " ".join(_present_order(sub["level"], ("train", *LEVELS))),
                     "conditions": " ".join(_present_order(sub["condition"], CONDITIONS)),
                     "kinds": " ".join(_present_order(sub["kind"], ("task", "activity")))})
    return pd.DataFrame(recs, columns=["eval", "used_for", "found", "episodes", "levels", "conditions", "kinds"])


def _present_order(values: pd.Series, order: Sequence[str]) -> list[str]:
    have = set(values)
    return [v for v in order if v in have] + sorted(str(v) for v in have - set(order))


def study_tables(rows: pd.DataFrame, cfg: ReportConfig, paper: Mapping[str, Any],
                 training: pd.DataFrame | None = None) -> dict[str, pd.DataFrame]:
    """Every table of the study computed from the episode rows, by name (the CSV file name);
    ``training``: ``training_times`` (the final weights' minutes of the training-time sweep)."""
    main = main_by_level(rows, cfg)
    return {
        "evaluations": evaluation_inventory(rows, cfg),
        "main_by_level": main,
        "l1_comparison": main[main["level"] == "L1"].reset_index(drop=True),
        "l4_by_task": l4_by_task(rows, cfg),
        "activity_by_level": activity_by_level(rows, cfg),
        "ablations": ablation_table(rows, cfg),
        "robustness": robustness_table(rows, cfg),
        "plasticity_new_task": plasticity_new_task(rows, cfg),
        "plasticity_activities": plasticity_activities(rows, cfg),
        "plasticity_original": plasticity_original(rows, cfg),
        "skill_by_level": skill_by_level(rows, cfg),
        "heat_soup": heat_soup_table(rows, cfg),
        "universal_per_task": universal_per_task(rows, cfg, paper.get("universal_per_task") or {}),
        "training_time": sweep_table(rows, cfg, "training_time", training=training),
        "training_doublings": training_doublings(rows, cfg, training),
        "seeds": seed_table(rows, cfg),
        "data_size": sweep_table(rows, cfg, "data_size"),
        "whole_activities": whole_activities(rows),
        "activity_progress": activity_progress(rows),
    }


# --------------------------------------------------------------------------------------
# hyper-parameters as used
#: Paper hyper-parameter -> (section, key) of ours; ``head_size`` is dim_model / n_heads.
PAPER_HPARAM_KEYS = {
    "mt_act": {"learning_rate": ("trainer", "lr"), "batch_size": ("trainer", "batch_size"),
               "feedforward_size": ("policy", "dim_feedforward"), "attention_heads": ("policy", "n_heads"),
               "chunk_size": ("policy", "chunk_size"), "dropout": ("policy", "dropout"),
               "encoder_layers": ("policy", "n_encoder_layers"), "decoder_layers": ("policy", "n_decoder_layers"),
               "language_embedding_size": ("policy", "lang_dim"), "epochs": ("trainer", "epochs")},
    "rt1": {"learning_rate": ("trainer", "lr"), "discrete_action_tokens": ("policy", "n_bins"),
            "batch_size": ("trainer", "batch_size"), "feedforward_size": ("policy", "dim_feedforward"),
            "attention_heads": ("policy", "n_heads"), "head_size": ("policy", "head_size"),
            "dropout": ("policy", "dropout"), "transformer_layers": ("policy", "n_layers"),
            "language_embedding_size": ("policy", "lang_dim")},
}


def run_config(params: Mapping[str, Any], run: str, complete: bool = True) -> dict[str, Any] | None:
    """``{"policy": name, "policy_params": {...}, "trainer": {...}}`` of a training run: its
    ``runs`` entry (``training.train.config_from_params``), else the policy of the same name
    with the shared trainer; None if params configure neither (or the run's policy). ``complete``: fill in the
    config dataclasses' defaults (imports the policy's package)."""
    runs, policies = dict(params.get("runs") or {}), dict(params.get("policies") or {})
    if run in runs and (runs[run] or {}).get("policy", run) in policies:
        from ..training.train import config_from_params

        c = config_from_params(params, run)
        name, pol, trainer = c["policy"]["name"], dict(c["policy"]["params"]), dict(c["trainer"])
    elif run not in runs and run in policies:
        name, pol, trainer = run, dict(policies[run]), dict(params.get("trainer") or {})
    else:
        return None
    if complete:
        from ..policies.registry import make_config
        from ..training.trainer import TrainerConfig

        pol = asdict(make_config(name, pol))
        tc = TrainerConfig.from_dict(trainer)
        trainer = asdict(tc) if is_dataclass(tc) else trainer
    return {"policy": name, "policy_params": pol, "trainer": trainer}


def _fmt_value(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt_value(x) for x in v) + "]"
    return str(v)


def hyperparameter_table(params: Mapping[str, Any], runs: Sequence[str], paper_hparams: Mapping[str, Mapping],
                         training: pd.DataFrame | None = None, complete: bool = True) -> pd.DataFrame:
    """The hyper-parameters of each run as used (from params' ``policies``/``runs`` and
    ``trainer`` sections), beside the paper's table for its policy: the paper's rows first,
    then every other setting of ours (paper column empty)."""
    recs = []
    for run in runs:
        c = run_config(params, run, complete)
        if c is None:
            recs.append({"run": run, "policy": "", "hyperparameter": "", "paper": "", "ours": "not configured",
                         "where": "params.yaml configures no such run, or not its policy"})
            continue
        sections = {"policy": dict(c["policy_params"]), "trainer": dict(c["trainer"])}
        pol = sections["policy"]
        if pol.get("dim_model") and pol.get("n_heads"):
            pol["head_size"] = int(pol["dim_model"]) // int(pol["n_heads"])
        paper = dict(paper_hparams.get(c["policy"]) or {})
        keys = PAPER_HPARAM_KEYS.get(c["policy"], {})
        used = set()
        for hp, value in paper.items():
            if hp == "epochs" and training is not None and run in set(training["run"]):
                r = training[training["run"] == run].iloc[0]
                seen, traj = r["epochs_seen"], r.get("trajectory_epochs", float("nan"))
                cap = sections["trainer"].get("epochs")
                ours = f"{seen:.2f} seen (cap {cap})" if pd.notna(seen) else f"cap {cap}, epochs seen not logged"
                if pd.notna(traj):  # the paper's epochs are these (the release: one sample per trajectory)
                    ours = f"{traj:.1f} trajectory-epochs, {ours.replace('seen', 'frame-epochs')}"
                recs.append({"run": run, "policy": c["policy"], "hyperparameter": hp, "paper": _fmt_value(value),
                             "ours": ours, "where": "results/training (samples seen / training set)"})
                used.add(("trainer", "epochs"))
                continue
            if hp == "compute":
                ours, where = "", "training wall time (results/training)"
                if training is not None and run in set(training["run"]):
                    r = training[training["run"] == run].iloc[0]
                    ours = f"{r['wall_s'] / 3600:.2f} h, {int(r['steps'])} steps"
                recs.append({"run": run, "policy": c["policy"], "hyperparameter": hp, "paper": str(value),
                             "ours": ours or "not trained", "where": where})
                continue
            section, key = keys.get(hp, ("policy", hp))
            used.add((section, key))
            ours = sections[section].get(key)
            recs.append({"run": run, "policy": c["policy"], "hyperparameter": hp, "paper": _fmt_value(value),
                         "ours": _fmt_value(ours) if key in sections[section] else "default",
                         "where": f"{section}.{key}"})
        for section in ("policy", "trainer"):
            for key, value in sections[section].items():
                if (section, key) in used or key == "head_size":
                    continue
                recs.append({"run": run, "policy": c["policy"], "hyperparameter": key, "paper": "",
                             "ours": _fmt_value(value), "where": f"{section}.{key}"})
    return pd.DataFrame(recs, columns=["run", "policy", "hyperparameter", "paper", "ours", "where"])
