"""A run's results for DVC: the curve gets samples seen, the final numbers are scalar metrics."""

import io
import json

import pandas as pd
import pytest

from roboagent_study.cli import main
from roboagent_study.training.summary import RUN_METRICS, run_metrics, with_samples_seen

LOG = ("epoch,step,train_loss,val_loss,lr,samples_per_s,wall_s\n"
       "0,50,2.0,,1e-4,40,10.0\n0,100,1.0,0.8,1e-4,40,20.5\n1,150,0.5,,1e-4,40,30.25\n")


def test_samples_seen_is_step_times_batch_where_the_trainer_logged_none():
    table = with_samples_seen(pd.read_csv(io.StringIO(LOG)), batch_size=8)
    assert table["samples_seen"].tolist() == [400, 800, 1200]
    assert list(table.columns[:3]) == ["epoch", "step", "samples_seen"]
    logged = table.assign(samples_seen=[1, 2, 3])
    assert with_samples_seen(logged, 8)["samples_seen"].tolist() == [1, 2, 3]   # the trainer's own column wins
    with pytest.raises(ValueError, match="batch_size must be >= 1, got 0"):
        with_samples_seen(table, 0)


def test_run_metrics_are_the_last_values():
    m = run_metrics(with_samples_seen(pd.read_csv(io.StringIO(LOG)), 8))
    assert m == {"val_loss": 0.8, "samples_seen": 1200}   # no wall time, no steps: dvc exp show stays readable
    assert tuple(sorted(m)) == RUN_METRICS
    none_yet = pd.DataFrame({"step": [5], "samples_seen": [40], "val_loss": [float("nan")]})
    assert run_metrics(none_yet)["val_loss"] is None
    with pytest.raises(ValueError, match=r"\['samples_seen'\] missing"):
        run_metrics(pd.DataFrame({"step": [1], "val_loss": [1.0]}))


def test_cli_reads_the_batch_size_from_the_run_record(tmp_path, capsys):
    run = tmp_path / "runs" / "r"
    run.mkdir(parents=True)
    (run / "metrics.csv").write_text(LOG)
    machine = {"cpu_model": "Some CPU", "cpu_kind": "Some CPU (AMX)", "cpu_flags": ["amx_bf16"], "cores": 16}
    (run / "run_config.json").write_text(json.dumps({"config": {"trainer": {"batch_size": 4}}, "machine": machine,
                                                     "num_threads": 16, "precision": "bf16", "n_train": 300,
                                                     "n_train_trajectories": 12}))
    (run / "snapshots.json").write_text(json.dumps({"budget.pt": {"samples": 400, "step": 100}}))
    out = tmp_path / "results" / "training"
    assert main(["train-summary", "r", "--metrics", str(run / "metrics.csv"), "--out", str(out)]) == 0
    assert pd.read_csv(out / "r_metrics.csv")["samples_seen"].tolist() == [200, 400, 600]
    assert not {"wall_s", "samples_per_s"} & set(pd.read_csv(out / "r_metrics.csv"))
    summary = json.loads((out / "r_summary.json").read_text())
    assert summary["samples_seen"] == 600 and tuple(summary) == RUN_METRICS   # the DVC metrics stay numbers
    record = json.loads((out / "r_run.json").read_text())   # the machine, threads, precision: not a metric
    assert (record["machine"], record["num_threads"], record["precision"]) == (machine, 16, "bf16")
    assert (record["samples"], record["steps"], record["frame_epochs"], record["trajectory_epochs"]) == \
        (600, 150, 2.0, 50.0)
    assert record["snapshots"] == {"budget.pt": {"samples": 400, "step": 100}} and "wall_s" not in record
    assert sorted(p.name for p in out.iterdir()) == ["r_metrics.csv", "r_run.json", "r_summary.json"]  # no temporary
    # the times, from the older log's own clock columns, go apart: results/timings/train_r.json
    timing = json.loads((tmp_path / "results" / "timings" / "train_r.json").read_text())
    assert (timing["wall_s"], timing["samples_per_s"], timing["steps"]) == (30.25, 40.0, 150)
    assert main(["train-summary", "r", "--metrics", str(tmp_path / "nope.csv"), "--out", str(out),
                 "--params", str(tmp_path / "p.yaml")]) == 2
    assert "no training log at" in capsys.readouterr().err


def test_samples_seen_is_the_trainers_own_count_where_logged():
    import pandas as pd

    from roboagent_study.training.summary import with_samples_seen

    log = pd.DataFrame({"step": [10, 20], "samples": [310, 600], "val_loss": [1.0, 0.5]})
    assert with_samples_seen(log, 32)["samples_seen"].tolist() == [310, 600]  # not 320 / 640


def test_the_times_come_from_the_trainers_timings_folder(tmp_path):
    """A run of today's trainer: the curve has no clock; train-summary reads ``--timings``."""
    run, clock = tmp_path / "runs" / "r", tmp_path / "runs" / "timings" / "r"
    run.mkdir(parents=True)
    clock.mkdir(parents=True)
    (run / "metrics.csv").write_text("epoch,step,train_loss,val_loss,samples\n0,2,1.0,,8\n0,4,0.5,0.7,16\n")
    (run / "run_config.json").write_text(json.dumps({"batch_size": 4}))
    (clock / "timings.csv").write_text("step,samples,wall_s,samples_per_s\n2,8,1.0,8.0\n4,16,2.0,12.0\n")
    (clock / "clock.json").write_text(json.dumps({"last": {"step": 4, "wall_s": 2.5},
                                                  "snapshots": {"budget.pt": {"step": 2, "wall_s": 1.0}}}))
    out = tmp_path / "results" / "training"
    assert main(["train-summary", "r", "--metrics", str(run / "metrics.csv"), "--timings", str(clock),
                 "--out", str(out)]) == 0
    timing = json.loads((tmp_path / "results" / "timings" / "train_r.json").read_text())
    assert timing == {"run": "r", "wall_s": 2.5, "samples_per_s": 10.0, "steps": 4, "samples": 16,
                      "snapshots": {"budget.pt": {"step": 2, "wall_s": 1.0}}}
    assert json.loads((out / "r_summary.json").read_text()) == {"samples_seen": 16, "val_loss": 0.7}
    # the run-time tables read them from there
    from roboagent_study.analysis import study, summary

    times = study.training_times(out).set_index("run")
    assert (times.loc["r", "wall_s"], times.loc["r", "budget_wall_s"], times.loc["r", "steps"]) == (2.5, 1.0, 4)
    assert summary.training_table(out).set_index("run").loc["r", "samples/s"] == "10.0"
