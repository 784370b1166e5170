"""The DVC pipeline at the smoke scale, end to end, in a scratch copy of the repository."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from PIL import Image

REPO = Path(__file__).resolve().parents[1]


def _copy_repo(dst: Path) -> None:
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=REPO, check=True,
                           capture_output=True, text=True).stdout.split()
    for f in files:
        src = REPO / f
        if src.is_file() and not f.startswith("results/"):
            (dst / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst / f)


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    pytest.importorskip("dvc")
    root = tmp_path_factory.mktemp("smoke_repo")
    _copy_repo(root)
    params = root / "params.yaml"
    params.write_text(params.read_text().replace("\nscale: default", "\nscale: smoke", 1))
    # the stages call `roboagent-study`: put this interpreter's scripts folder on PATH
    path = os.pathsep.join([os.path.dirname(sys.executable), os.environ.get("PATH", "")])
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "MUJOCO_GL": "egl", "PATH": path}
    subprocess.run(["git", "init", "-q"], cwd=root, check=True)
    proc = subprocess.run([sys.executable, "-m", "dvc", "repro"], cwd=root, env=env, capture_output=True,
                          text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]
    return root


def test_dataset_report_outputs(smoke_run):
    out = smoke_run / "results" / "dataset"
    for name in ("skill_distribution", "sample_pick_butter_drawer", "sample_flap_open_oven"):
        for suffix in (".png", ".pdf"):
            assert (out / f"{name}{suffix}").stat().st_size > 1000
        with Image.open(out / f"{name}.png") as im:
            assert im.size[0] > 200 and im.size[1] > 100
    landscape = pd.read_csv(out / "landscape.csv")
    # 6 tasks x 2 demos, the Pick tasks 1.5x: 14 trajectories; ours + the paper's 10 rows
    assert landscape.iloc[0]["trajectories"] == 14 and len(landscape) == 11
    skills = pd.read_csv(out / "skill_distribution.csv")
    assert len(skills) == 12 and abs(skills["percent"].sum() - 100) < 1e-6
    activities = pd.read_csv(out / "activities.csv")
    assert len(activities) == 28 and set(activities["activity"]) >= {"Heat Soup", "Cleaning Up"}


def test_executed_notebook_is_a_pipeline_output(smoke_run):
    assert (smoke_run / "build" / "notebooks" / "01_dataset.ipynb").exists()
    assert not list((smoke_run / "notebooks").glob("*.ipynb")), "notebook sources stay jupytext scripts"


def _params(root):
    import yaml

    return yaml.safe_load((root / "params.yaml").read_text())


def test_training_and_evaluation_outputs(smoke_run):
    params = _params(smoke_run)
    for run in [*params["runs"], *params["plasticity_runs"], *params["finetune_runs"]]:
        metrics = pd.read_csv(smoke_run / "results" / "training" / f"{run}_metrics.csv")
        assert {"step", "train_loss", "val_loss"} <= set(metrics.columns) and metrics["step"].max() >= 1, run
        assert (smoke_run / "runs" / run / "last.pt").exists(), run
    need = {"method", "run", "task", "level", "condition", "seed", "success", "steps"}
    for name, spec in params["evals"].items():
        rows = pd.read_csv(smoke_run / "results" / "evaluation" / name / "episodes.csv")
        assert need <= set(rows.columns) and len(rows) >= 1, name
        assert set(rows["run"]) == {spec["run"]}, name
        assert rows["seed"].min() >= 1_000_000, "evaluation seeds never overlap training seeds"
        assert rows["success"].isin([0, 1]).all()
    rows = pd.read_csv(smoke_run / "results" / "evaluation" / "mt_act" / "episodes.csv")
    assert set(rows["task"]) == {"slide_open_drawer_l2r", "pick_butter_drawer", "flap_open_oven"}
    assert set(rows["method"]) == {"mt_act"} and set(rows["level"]) == {"L1"}
    robust = pd.read_csv(smoke_run / "results" / "evaluation" / "mt_act_robustness" / "episodes.csv")
    assert set(robust["condition"]) == {"none", "blocked_1", "blocked_2", "blocked_3", "perturbed"}
    acts = pd.read_csv(smoke_run / "results" / "evaluation" / "mt_act_activities" / "episodes.csv")
    assert set(acts["kind"]) == {"activity"} and acts["activity"].nunique() == 6
    vil = pd.read_csv(smoke_run / "results" / "evaluation" / "vil" / "episodes.csv")
    assert set(vil["method"]) == {"vil"}


def test_augmentation_outputs(smoke_run):
    import json

    metrics = json.loads((smoke_run / "results" / "augmentation" / "metrics.json").read_text())
    assert 0.5 < metrics["robot_mask_iou"] <= 1.0 and "object_mask_iou" in metrics
    with Image.open(smoke_run / "results" / "augmentation" / "augmentation.png") as im:
        assert im.size[0] > 200
    assert list((smoke_run / "data" / "augmented").rglob("*.h5"))
    assert list((smoke_run / "data" / "plasticity_aug").rglob("*.h5"))


def test_report_lists_every_claim_and_figures_are_images(smoke_run):
    from roboagent_study.reference import paper_numbers

    report = (smoke_run / "results" / "REPORT.md").read_text()
    for claim in paper_numbers()["claims"]:
        assert claim["id"] in report, claim["id"]
    figures = sorted((smoke_run / "results" / "figures").glob("*.png"))
    assert len(figures) >= 8
    for f in figures:
        with Image.open(f) as im:
            im.verify()
    assert list((smoke_run / "results" / "tables").glob("*.csv"))


def test_searches_record_their_choice_and_the_report_shows_it(smoke_run):
    import json

    params = _params(smoke_run)
    for name in params["searches"]:
        summary = json.loads((smoke_run / "results" / "search" / f"{name}.json").read_text())
        rows = pd.read_csv(smoke_run / "results" / "search" / f"{name}.csv")
        assert len(rows) == summary["points"] == 2 and rows["val_loss"].notna().all(), name
        assert summary["best_val_loss"] == rows["val_loss"].min()
    report = (smoke_run / "results" / "REPORT.md").read_text()
    assert "### Hyper-parameter searches" in report and "budget of 10 min" in report
