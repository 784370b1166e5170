"""The budget table counts a run trained past its budget at its budget.pt, and gives trajectory-epochs."""

import json

import pandas as pd

from roboagent_study.analysis import study
from roboagent_study.reference import paper_numbers

PARAMS = {"budgets": {"main": {"samples": 800}},
          "runs": {"mt_act": {"policy": "mt_act", "budget": "main", "train_to": {"samples": 3200}},
                   "vil": {"policy": "vil", "budget": "main"}}}


def _write_run(root, run, samples, budget=None, n_traj=40):
    steps = samples // 8
    pd.DataFrame({"epoch": [0, 0], "step": [steps // 2, steps], "train_loss": [2.0, 1.0], "val_loss": [None, 0.5],
                  "wall_s": [10.0, 20.0], "samples": [samples // 2, samples], "epochs_seen": [0.1, 0.2],
                  "trajectory_epochs": [samples / 2 / n_traj, samples / n_traj]}).to_csv(
        root / f"{run}_metrics.csv", index=False)
    record = {"machine": {"cpu_kind": "Some Xeon (AMX)"}, "num_threads": 16, "precision": "bf16",
              "snapshots": {} if budget is None else {"budget.pt": {"samples": budget, "step": budget // 8,
                                                                    "epochs_seen": 0.05, "wall_s": 5.0,
                                                                    "trajectory_epochs": budget / n_traj}}}
    (root / f"{run}_run.json").write_text(json.dumps(record))


def test_a_run_trained_past_its_budget_is_counted_at_its_budget_snapshot(tmp_path):
    _write_run(tmp_path, "mt_act", 3200, budget=800)
    _write_run(tmp_path, "vil", 800)
    training = study.training_times(tmp_path)
    row = training.set_index("run").loc["mt_act"]
    assert (row["trajectory_epochs"], row["cpu_kind"], row["num_threads"], row["precision"]) == (
        80.0, "Some Xeon (AMX)", 16, "bf16")
    assert (row["budget_samples"], row["budget_steps"], row["budget_trajectory_epochs"]) == (800.0, 100.0, 20.0)
    table = study.budget_table(PARAMS, training).set_index("run")
    assert table.loc["mt_act", ["checkpoint", "samples", "steps", "trajectory_epochs"]].tolist() == [
        "budget.pt", 800.0, 100.0, 20.0]
    assert table.loc["vil", "checkpoint"] == "final" and not table["unequal"].any()   # 800 and 800: equal
    _write_run(tmp_path, "mt_act", 3200, budget=None)   # budget.pt never written: not counted as equal
    table = study.budget_table(PARAMS, study.training_times(tmp_path)).set_index("run")
    assert pd.isna(table.loc["mt_act", "samples"])
    hp = study.hyperparameter_table({"policies": {"mt_act": {}}, "trainer": {"epochs": 1000},
                                     "runs": {"mt_act": {"policy": "mt_act"}}}, ["mt_act"],
                                    paper_numbers()["hyperparameters"], training, complete=False)
    assert hp.set_index("hyperparameter").loc["epochs", "ours"] == "80.0 trajectory-epochs, 0.20 frame-epochs (cap 1000)"
