"""What DVC shows of the committed study: scalar metrics, plots that render, no stray files."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from roboagent_study.evaluation.metrics import FLAT_FIELDS, flat_summary
from roboagent_study.evaluation.results import read_rows
from roboagent_study.training.summary import RUN_METRICS

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "results"
#: The plots of dvc.yaml that draw one line per training run.
RUN_PLOTS = ("val_loss_by_step", "val_loss_by_samples", "train_loss_by_step")


def _params():
    return yaml.safe_load((REPO / "params.yaml").read_text())


def _runs():
    p = _params()
    return [*p["runs"], *p["plasticity_runs"], *p["finetune_runs"]]


def _plots():
    return {k: v for d in yaml.safe_load((REPO / "dvc.yaml").read_text())["plots"] for k, v in d.items()}


def _dvc(*args):
    env = {**os.environ, "PATH": os.pathsep.join([os.path.dirname(sys.executable), os.environ.get("PATH", "")])}
    proc = subprocess.run([sys.executable, "-m", "dvc", *args], cwd=REPO, env=env, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    return proc.stdout


def test_every_run_has_a_line_in_the_training_plots():
    plots = _plots()
    for name in RUN_PLOTS:
        files = set(plots[name]["y"])
        assert files == {f"results/training/{r}_metrics.csv" for r in _runs()}, name


def test_results_training_holds_only_what_the_train_stages_write():
    written = {f"{r}_{suffix}" for r in _runs() for suffix in ("metrics.csv", "summary.json")}
    records = {f"{r}_run.json" for r in _runs()}   # the run's record (machine, threads, epochs): newer stages
    assert written <= {p.name for p in (RESULTS / "training").iterdir()} <= written | records


def _committed_evals() -> list[str]:
    """The evals of params.yaml with committed rows (an eval added since the last default run has
    none until the study is re-run; the report lists it as not found)."""
    names = [n for n in _params()["evals"] if (RESULTS / "evaluation" / n / "episodes.csv").is_file()]
    assert len(names) >= 10
    return names


def test_committed_evaluation_metrics_are_flat_and_recomputed_from_the_rows():
    for name in _committed_evals():
        folder = RESULTS / "evaluation" / name
        summary = json.loads((folder / "summary.json").read_text())
        assert summary == json.loads(json.dumps(flat_summary(read_rows(folder / "episodes.csv")))), name
        entries = [summary.get("activities", {})] if "activities" in summary else []
        entries += [v for k, v in summary.items() if k != "activities"]
        while entries:  # level -> fields, or level -> condition -> fields
            e = entries.pop()
            if "success" in e:
                assert set(e) == set(FLAT_FIELDS), (name, e)
            else:
                entries += list(e.values())


def test_committed_training_metrics_are_the_runs_final_numbers():
    for run in _runs():
        metrics = json.loads((RESULTS / "training" / f"{run}_summary.json").read_text())
        assert tuple(metrics) == RUN_METRICS and metrics["samples_seen"] >= metrics["steps"] >= 1, run


def test_dvc_metrics_and_plots_show_the_committed_results(tmp_path):
    pytest.importorskip("dvc")
    shown = json.loads(_dvc("metrics", "show", "--json"))
    (rev,) = shown.values()
    assert not rev.get("error"), rev
    files = rev["data"]
    for name in _committed_evals():
        data = files[f"results/evaluation/{name}/summary.json"]["data"]
        assert any(k.startswith("L") for k in data) or "activities" in data, name
    assert "robot_mask_iou" in files["results/augmentation/metrics.json"]["data"]
    plots = json.loads(_dvc("plots", "show", "--json", "-o", str(tmp_path / "plots")))
    assert not plots.get("errors"), plots["errors"]   # `dvc plots show` exits 0 even when a plot fails
    assert set(plots["data"]) == set(_plots())
    for name, [plot] in plots["data"].items():
        assert plot["content"]["data"]["values"], name
