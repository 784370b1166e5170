"""``results/SUMMARY.md``: the study's measured figures on one page, generated from result files.

Nothing in it is typed: success rates come from the evaluations' ``episodes.csv`` rows, run times
and speeds from the stages' timing files, apart from the results they time (``timings/train_<run>.json``,
``timings/eval_<eval>.json``, the data stages' ``timings/<stage>.json``; an older generation's
``<run>_metrics.csv`` clock columns and ``evaluation/<eval>/timing.json``), the augmentation's
``metrics.json`` and ``timing.json`` and the collections' ``collect_summary.json`` (sizes). The
``report`` stage rewrites it;
the README links to it instead of quoting numbers that would drift from the results.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from roboagent_study.analysis import study
from roboagent_study.analysis.report import write_report
from roboagent_study.data.files import timings_path
from roboagent_study.evaluation import metrics

SUMMARY_MD = "SUMMARY.md"
NONE = "no result file"


def _pct(rate: float) -> str:
    return f"{100 * rate:.1f}%"


def _num(x: Any, digits: int = 1) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return f"{x:,.{digits}f}"


def success_table(rows: pd.DataFrame) -> pd.DataFrame:
    """Task episodes: success per evaluation, level and condition, with the 95% Wilson interval."""
    t = metrics.level_table(rows, by=("eval", "run", "level", "condition"))
    return pd.DataFrame({"eval": t["eval"], "run": t["run"], "level": t["level"], "condition": t["condition"],
                         "episodes": t["n"].astype(int),
                         "success": [f"{_pct(r)} [{100 * lo:.1f}, {100 * hi:.1f}]"
                                     for r, lo, hi in zip(t["success_rate"], t["ci_low"], t["ci_high"])]})


def activity_table(rows: pd.DataFrame) -> pd.DataFrame:
    """Whole-activity episodes: how many of them completed every task, per evaluation."""
    acts = rows[rows["kind"] == "activity"] if "kind" in rows else rows.iloc[:0]
    g = acts.groupby("eval")["success"].agg(["count", "sum"]).reset_index()
    return pd.DataFrame({"eval": g["eval"], "episodes": g["count"].astype(int),
                         "completed": g["sum"].astype(int)})


def training_table(training_dir: str | os.PathLike) -> pd.DataFrame:
    """Per run: optimizer steps, wall minutes, training speed (median samples/s over its log: the
    run's ``timings/train_<run>.json``, else an older curve's column) and the best validation loss."""
    times = study.training_times(training_dir)
    speed = []
    for run in times["run"]:
        timing = study.read_json(timings_path(f"train_{run}", Path(training_dir).parent)) or {}
        if timing.get("samples_per_s") is not None:
            speed.append(float(timing["samples_per_s"]))
            continue
        m = pd.read_csv(Path(training_dir) / f"{run}_metrics.csv")
        s = m["samples_per_s"].dropna() if "samples_per_s" in m else pd.Series(dtype=float)
        speed.append(float(s.median()) if len(s) else float("nan"))
    return pd.DataFrame({"run": times["run"], "steps": times["steps"],
                         "samples": [_num(v, 0) for v in times["samples"]],
                         "frame-epochs": [_num(v, 2) for v in times["epochs_seen"]],
                         "trajectory-epochs (paper: 2,000)": [_num(v, 1) for v in times["trajectory_epochs"]],
                         "minutes": [_num(w / 60, 2) for w in times["wall_s"]],
                         "samples/s": [_num(s) for s in speed],
                         "machine": [str(k) if isinstance(k, str) else "" for k in times["cpu_kind"]],
                         "precision": [str(k) if isinstance(k, str) else "" for k in times["precision"]],
                         "best val loss": [_num(v, 4) for v in times["best_val_loss"]]})


REPRO_CALLS = Path("results/repro_calls.csv")


def repro_calls_table(path: str | os.PathLike = REPRO_CALLS) -> pd.DataFrame:
    """The ``make repro`` calls recorded so far (``roboagent_study.repro``): start, wall minutes, exit
    status, arguments and the machine each ran on (the call that writes this summary is not among them:
    its row is appended when it ends)."""
    cols = ["start (UTC)", "minutes", "rc", "args", "machine", "precision", "MT-ACT samples/s", "env steps/s"]
    path = Path(path)
    if not path.exists():
        return pd.DataFrame(columns=cols)
    calls = pd.read_csv(path, keep_default_na=False)
    get = lambda c: calls[c] if c in calls else [""] * len(calls)  # noqa: E731 (older files lack the machine)
    return pd.DataFrame({"start (UTC)": calls["start_utc"], "minutes": [_num(float(w) / 60, 1) for w in calls["wall_s"]],
                         "rc": calls["rc"], "args": calls["args"], "machine": get("cpu_kind"),
                         "precision": get("precision"), "MT-ACT samples/s": get("train_samples_per_s"),
                         "env steps/s": get("env_steps_per_s")}, columns=cols)


def evaluation_speed_table(timings: Mapping[str, Mapping]) -> pd.DataFrame:
    recs = [{"eval": name, "episodes": t.get("episodes"), "minutes": _num((t.get("elapsed_s") or float("nan")) / 60, 2),
             "episodes/min": _num(t.get("episodes_per_min")), "env steps/s": _num(t.get("steps_per_s")),
             "render / sim / policy share": "/".join(f"{100 * t.get(k, 0):.0f}%"
                                                     for k in ("render_share", "sim_share", "policy_share"))}
            for name, t in timings.items()]
    return pd.DataFrame(recs, columns=["eval", "episodes", "minutes", "episodes/min", "env steps/s",
                                       "render / sim / policy share"])


def augmentation_table(m: Mapping | None) -> pd.DataFrame:
    """The augment stage's mask quality (against simulator segmentation) and throughput."""
    if not m:
        return pd.DataFrame(columns=["figure", "value"])
    recs = [("robot mask IoU", _num(m.get("robot_mask_iou"), 3)),
            ("object mask IoU", _num(m.get("object_mask_iou"), 3)),
            ("robot pixels preserved", _pct(m["robot_preservation"]) if m.get("robot_preservation") is not None else "-"),
            ("temporal mask IoU", _num(m.get("temporal_mask_iou"), 3)),
            ("augmented frames in the dataset", _num(m.get("dataset_frames"), 0)),
            ("augmented frames written per second", _num(m.get("dataset_frames_per_s"))),
            ("minutes augmenting the dataset", _num(m.get("dataset_minutes"), 2))]
    return pd.DataFrame(recs, columns=["figure", "value"])


def collection_table(summaries: Mapping[str, Mapping | None]) -> pd.DataFrame:
    """Per dataset (``collect_summary.json``): files and size on disk, and its last collect call."""
    recs = []
    for name, s in summaries.items():
        if not s:
            continue
        recs.append({"data": name, "files": s.get("files"), "GB": _num((s.get("bytes") or 0) / 1e9, 2),
                     "demos kept (last call)": s.get("demos_kept_now"),
                     "failed attempts (last call)": s.get("demos_failed_now"),
                     "steps (last call)": s.get("steps_now"),
                     "minutes (last call)": _num((s.get("wall_s_now") or float("nan")) / 60, 2)})
    return pd.DataFrame(recs, columns=["data", "files", "GB", "demos kept (last call)", "failed attempts (last call)",
                                       "steps (last call)", "minutes (last call)"])


def summary_tables(results_dir: str | os.PathLike, params: Mapping[str, Any]) -> dict[str, pd.DataFrame]:
    """Every table of SUMMARY.md, from the files under ``results_dir`` and the collections' logs."""
    root = Path(results_dir)
    rows = study.load_rows(root / "evaluation")
    timings = study.load_eval_timings(root / "evaluation")
    aug_dir = Path(params["augment"]["results"])
    aug_timing = study.read_json(aug_dir / "timing.json")   # speeds apart from the measures (re-runs differ)
    aug = _merged(study.read_json(aug_dir / "metrics.json"), aug_timing)
    collects = {"demonstrations": _merged(study.read_json(Path(params["collect"]["out"]) / "collect_summary.json"),
                                          study.read_json(timings_path("collect", root)))}
    plasticity = (params.get("plasticity") or {}).get("collect") or {}
    if plasticity.get("out"):
        collects["plasticity task"] = _merged(study.read_json(Path(plasticity["out"]) / "collect_summary.json"),
                                              study.read_json(timings_path("collect_plasticity", root)))
    stages = study.stage_times(study.training_times(root / "training"), timings, aug_timing,
                               study.read_json(timings_path("collect", root)))
    return {"success": success_table(rows), "activities": activity_table(rows),
            "training": training_table(root / "training"), "evaluation_speed": evaluation_speed_table(timings),
            "augmentation": augmentation_table(aug), "collection": collection_table(collects),
            "stage_times": stages, "repro_calls": repro_calls_table()}


def _merged(*parts: Mapping | None) -> dict | None:
    """The files' keys together (a dataset's record and its stage's timings); None if none is there."""
    have = [p for p in parts if p]
    return {k: v for p in have for k, v in p.items()} if have else None


def _md(df: pd.DataFrame) -> str:
    return f"_{NONE}_\n" if df.empty else df.to_markdown(index=False, disable_numparse=True) + "\n"


def render_summary(tables: Mapping[str, pd.DataFrame], scale: str) -> str:
    stages = tables["stage_times"]
    total = float(stages.loc[stages["stage"] == "total", "seconds"].iloc[0]) if len(stages) else 0.0
    return "\n".join([
        "# Study summary", "",
        f"Generated by the `report` stage at scale `{scale}` from the result files under `results/` "
        "(do not edit: `dvc repro` rewrites it). Claims and verdicts: [REPORT.md](REPORT.md).", "",
        "## Success by evaluation and level", "",
        "Task episodes; 95% Wilson intervals. Rows: `evaluation/<eval>/episodes.csv`.", "",
        _md(tables["success"]),
        "## Whole activities", "", "Episodes that chain every task of an activity, and how many completed.", "",
        _md(tables["activities"]),
        "## Training runs", "",
        "From `training/<run>_metrics.csv` (steps, best validation loss) and `timings/train_<run>.json` (wall time, "
        "speed).", "",
        _md(tables["training"]),
        "## Evaluation speed", "", "From `timings/eval_<eval>.json` (the eval stages' times).", "",
        _md(tables["evaluation_speed"]),
        "## Augmentation", "", "From `augmentation/metrics.json` (masks measured against simulator segmentation).", "",
        _md(tables["augmentation"]),
        "## Demonstrations", "", "From the datasets' `collect_summary.json` and the collect stages' "
        "`timings/<stage>.json` (the last call).", "",
        _md(tables["collection"]),
        "## Run time", "",
        f"The measured stages took {total / 60:.1f} minutes in all (per stage: `tables/run_times.csv`). The "
        "`make repro` calls recorded so far (`repro_calls.csv`; the call writing this file is appended when it "
        "ends), with the machine each ran on and its benchmark:", "",
        _md(tables.get("repro_calls", pd.DataFrame()))])


def write_summary(results_dir: str | os.PathLike, params: Mapping[str, Any]) -> Path:
    """Write ``<results_dir>/SUMMARY.md`` (through a temporary file renamed into place)."""
    text = render_summary(summary_tables(results_dir, params), str(params.get("scale")))
    return write_report(Path(results_dir) / SUMMARY_MD, text)
