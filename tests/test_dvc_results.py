"""What DVC shows of the committed study: a readable number of scalar metrics (every evaluation's success
rates; intervals and episode counts in tables.json), plots that render, no stray files."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from roboagent_study.evaluation.metrics import FLAT_FIELDS, flat_summary
from roboagent_study.evaluation.results import read_rows
from roboagent_study.evaluation.summary import metric_summary, tables
from roboagent_study.training.summary import RUN_METRICS

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "results"
#: The plots of dvc.yaml that draw one line per training run.
RUN_PLOTS = ("val_loss_by_step", "val_loss_by_samples", "train_loss_by_step")
#: The most metric columns `dvc exp show` may have for the committed study (one screen's worth of
#: success rates, the runs' final numbers and the augmentation's headline numbers).
MAX_METRIC_COLUMNS = 150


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


@pytest.mark.committed_results
def test_committed_evaluation_metrics_are_the_success_rates_recomputed_from_the_rows():
    for name in _committed_evals():
        folder = RESULTS / "evaluation" / name
        rows = read_rows(folder / "episodes.csv")
        summary = json.loads((folder / "summary.json").read_text())
        assert summary == json.loads(json.dumps(metric_summary(flat_summary(rows)))), \
            f"{name}: summary.json is not what the eval stage writes from its rows (re-run the stage)"
        levels = json.loads((folder / "tables.json").read_text()).get("levels")
        assert levels == json.loads(json.dumps(flat_summary(rows))), f"{name}: tables.json lacks the intervals"
        entries = [levels]
        while entries:  # level -> fields, or level -> condition -> fields, activities -> level -> fields
            e = entries.pop()
            if "success" in e:
                assert set(e) == set(FLAT_FIELDS), (name, e)
            else:
                entries += list(e.values())


def _leaves(d: dict, prefix: str = ""):
    """DVC's columns of a metrics file: dicts flattened to dotted keys, lists dropped."""
    for k, v in d.items():
        if isinstance(v, dict):
            yield from _leaves(v, f"{prefix}{k}.")
        elif not isinstance(v, list):
            yield f"{prefix}{k}"


def _declared_metric_files() -> list[str]:
    """Every metrics file of dvc.yaml, foreach stages expanded over their params.yaml section."""
    params, files = _params(), []
    for stage in yaml.safe_load((REPO / "dvc.yaml").read_text())["stages"].values():
        body = stage.get("do", stage)
        keys = [None]
        if "foreach" in stage:
            section = stage["foreach"].removeprefix("${").removesuffix("}")
            keys = list(params[section])
        for m in body.get("metrics", []):
            path = next(iter(m)) if isinstance(m, dict) else m
            files += [path if key is None else path.replace("${key}", key) for key in keys]
    return files


def _metric_columns(path: str) -> list[str]:
    """The columns ``path`` gives `dvc exp show`: an evaluation's summary.json as its stage writes it from the
    committed rows (the committed file must equal it: the test above), any other file as committed."""
    file = REPO / path
    if file.name == "summary.json" and file.parent.parent == RESULTS / "evaluation":
        rows = read_rows(file.parent / "episodes.csv")
        assert rows, f"{path}: no committed rows"
        return list(_leaves(metric_summary(tables(rows)["levels"])))
    assert file.is_file(), f"{path}: declared a metric in dvc.yaml, not committed"
    return list(_leaves(json.loads(file.read_text())))


@pytest.mark.committed_results
def test_dvc_exp_show_has_a_readable_number_of_metric_columns_with_every_evaluations_success():
    files = _declared_metric_files()
    evals = [f"results/evaluation/{e}/summary.json" for e in _params()["evals"]]
    assert set(evals) <= set(files) and "results/augmentation/metrics.json" in files
    columns = {f: _metric_columns(f) for f in files}
    total = sum(len(c) for c in columns.values())
    assert total <= MAX_METRIC_COLUMNS, f"{total} metric columns (at most {MAX_METRIC_COLUMNS}): " \
        f"{sorted(((len(c), f) for f, c in columns.items()), reverse=True)[:5]}"
    for f in evals:
        assert columns[f] and all(c.endswith("success") for c in columns[f]), (f, columns[f])
    successes = sum(c.endswith("success") for cs in columns.values() for c in cs)
    assert successes == sum(len(columns[f]) for f in evals) >= len(evals)


@pytest.mark.committed_results
def test_committed_training_metrics_are_the_runs_final_numbers():
    for run in _runs():
        metrics = json.loads((RESULTS / "training" / f"{run}_summary.json").read_text())
        assert tuple(metrics) == RUN_METRICS and metrics["samples_seen"] >= 1, run   # no times: deterministic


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
