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
    assert landscape.iloc[0]["trajectories"] == 7 and len(landscape) == 11   # ours + the paper's 10 rows
    skills = pd.read_csv(out / "skill_distribution.csv")
    assert len(skills) == 12 and abs(skills["percent"].sum() - 100) < 1e-6
    activities = pd.read_csv(out / "activities.csv")
    assert len(activities) == 28 and set(activities["activity"]) >= {"Heat Soup", "Cleaning Up"}


def test_executed_notebook_is_a_pipeline_output(smoke_run):
    assert (smoke_run / "build" / "notebooks" / "01_dataset.ipynb").exists()
    assert not list((smoke_run / "notebooks").glob("*.ipynb")), "notebook sources stay jupytext scripts"


def test_training_and_evaluation_outputs(smoke_run):
    metrics = pd.read_csv(smoke_run / "results" / "training" / "mt_act_metrics.csv")
    assert {"step", "train_loss", "val_loss"} <= set(metrics.columns) and metrics["step"].max() >= 1
    assert (smoke_run / "runs" / "mt_act" / "best.pt").exists()
    rows = pd.read_csv(smoke_run / "results" / "evaluation" / "mt_act" / "episodes.csv")
    need = {"method", "run", "task", "level", "condition", "seed", "success", "steps"}
    assert need <= set(rows.columns)
    assert set(rows["task"]) == {"slide_open_drawer_l2r", "pick_butter_drawer", "flap_open_oven"}
    assert set(rows["method"]) == {"mt_act"} and set(rows["level"]) == {"L1"}
    assert rows["seed"].min() >= 1_000_000, "evaluation seeds never overlap training seeds"
    assert rows["success"].isin([0, 1]).all()
