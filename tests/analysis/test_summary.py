"""results/SUMMARY.md is computed from result files: change a file, the page changes."""

import json

import pandas as pd

from roboagent_study.analysis import summary
from roboagent_study.evaluation.results import EPISODE_COLUMNS, write_rows_atomic


def episodes(ev, level, task, successes, n=10):
    """``n`` task episodes of ``task``, the first ``successes`` of them successful."""
    return [{**dict.fromkeys(EPISODE_COLUMNS, 0.0), "method": ev, "run": ev, "kind": "task", "task": task,
             "skill": "pick", "activity": "", "level": level, "condition": "none", "episode": i, "seed": i,
             "success": int(i < successes), "steps": 10, "tasks_completed": int(i < successes), "n_tasks": 1,
             "blocked_views": "", "perturbation": ""} for i in range(n)]


def activity_episodes(ev, activity, completed, n_tasks=4):
    return [{**r, "kind": "activity", "task": "", "activity": activity, "success": int(c == n_tasks),
             "tasks_completed": c, "n_tasks": n_tasks} for r, c in zip(episodes(ev, "L1", "", 0, len(completed)), completed)]


def _results(root, successes=7):
    ev = root / "results" / "evaluation"
    rows = episodes("mt_act", "L1", "pick_butter_drawer", successes) + episodes("mt_act", "L2", "flap_open_oven", 1)
    write_rows_atomic(ev / "mt_act" / "episodes.csv", rows)
    acts = activity_episodes("mt_act_activities", "Heat Soup", [4, 1, 4])
    write_rows_atomic(ev / "mt_act_activities" / "episodes.csv", acts)
    (ev / "mt_act" / "timing.json").write_text(json.dumps(
        {"episodes": 20, "elapsed_s": 120.0, "episodes_per_min": 10.0, "steps_per_s": 33.3,
         "render_share": 0.5, "sim_share": 0.2, "policy_share": 0.3}))
    tr = root / "results" / "training"
    tr.mkdir(parents=True)
    pd.DataFrame({"epoch": [0, 0, 1], "step": [50, 100, 150], "train_loss": [1.0, 0.5, 0.4],
                  "val_loss": [None, 0.6, 0.45], "samples_per_s": [40.0, 44.0, 48.0],
                  "wall_s": [60.0, 120.0, 180.0]}).to_csv(tr / "mt_act_metrics.csv", index=False)
    aug = root / "results" / "augmentation"
    aug.mkdir(parents=True)
    (aug / "metrics.json").write_text(json.dumps({"robot_mask_iou": 0.9912, "object_mask_iou": 0.5, "robot_preservation": 1.0,
                                                  "temporal_mask_iou": 0.8, "dataset_frames": 1234}))
    (aug / "timing.json").write_text(json.dumps({"dataset_frames_per_s": 50.0, "dataset_minutes": 0.41,
                                                 "dataset_run": {"seconds": 24.6, "frames": 1234}}))
    data = root / "data" / "roboset_sim"
    data.mkdir(parents=True)
    (data / "collect_summary.json").write_text(json.dumps({"files": 14, "bytes": 2.5e9, "demos_kept": 14}))
    (root / "results" / "timings").mkdir()   # the collect stage's call: times apart from the data
    (root / "results" / "timings" / "collect.json").write_text(json.dumps(
        {"demos_kept_now": 14, "demos_failed_now": 1, "steps_now": 560, "wall_s_now": 90.0}))
    return {"scale": "smoke", "augment": {"results": str(aug)}, "collect": {"out": str(data)},
            "plasticity": {"collect": {"out": str(root / "data" / "plasticity")}}}


def test_summary_holds_the_measured_figures(tmp_path):
    params = _results(tmp_path)
    text = summary.write_summary(tmp_path / "results", params).read_text()
    assert "scale `smoke`" in text
    assert "70.0% [39.7, 89.2]" in text                   # L1: 7 of 10, Wilson interval
    assert "10.0% [1.8, 40.4]" in text                     # L2: 1 of 10
    acts = summary.summary_tables(tmp_path / "results", params)["activities"]
    assert acts.to_dict("records") == [{"eval": "mt_act_activities", "episodes": 3, "completed": 2}]
    train = summary.summary_tables(tmp_path / "results", params)["training"].iloc[0]
    assert (train["steps"], train["minutes"], train["samples/s"], train["best val loss"]) == (150, "3.00", "44.0", "0.4500")
    assert "0.991" in text and "1,234" in text and "2.50" in text  # augmentation IoU, frames; 2.5 GB of demos
    # the times come from the timing files, apart from the data and the measures
    tables = summary.summary_tables(tmp_path / "results", params)
    collection = tables["collection"].iloc[0]
    assert (collection["files"], collection["demos kept (last call)"], collection["minutes (last call)"]) == (14, 14, "1.50")
    assert dict(tables["augmentation"].values)["augmented frames written per second"] == "50.0"
    stages = tables["stage_times"].set_index("stage")["seconds"]
    assert (stages["collect"], stages["augment"]) == (90.0, 24.6)
    # the page follows the files: one more success changes the row
    _results(tmp_path / "again", successes=8)
    again = summary.write_summary(tmp_path / "again" / "results", params | {
        "augment": {"results": str(tmp_path / "again" / "results" / "augmentation")}}).read_text()
    assert "80.0%" in again and "70.0%" not in again


def test_summary_of_nothing_says_so(tmp_path):
    params = {"scale": "default", "augment": {"results": str(tmp_path / "none")}, "collect": {"out": str(tmp_path)}}
    text = summary.write_summary(tmp_path, params).read_text()
    assert text.count(f"_{summary.NONE}_") == 6 and "0.0 minutes" in text


def test_the_repro_calls_table_reads_old_and_new_rows(tmp_path):
    from roboagent_study.analysis.summary import repro_calls_table
    from roboagent_study.repro import append_call

    path = tmp_path / "calls.csv"
    path.write_text("start_utc,end_utc,wall_s,rc,args\n2026-01-01T00:00:00Z,2026-01-01T01:00:00Z,3600,0,\n")
    append_call(path, {"start_utc": "2026-01-02T00:00:00Z", "wall_s": 600, "rc": 0, "args": "",
                       "cpu_kind": "AMD EPYC (AVX-512 BF16)", "precision": "bf16", "train_samples_per_s": 101.5,
                       "env_steps_per_s": 70.2})
    t = repro_calls_table(path)
    assert list(t["minutes"]) == ["60.0", "10.0"] and list(t["machine"]) == ["", "AMD EPYC (AVX-512 BF16)"]
    assert repro_calls_table(tmp_path / "none.csv").empty
