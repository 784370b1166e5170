"""The augmentation's stages: the `augment` CLI stage writes the training data; the notebook
stage (02_augmentation) only measures and draws, reading the augment stage's log, with a paragraph
of measured numbers above each figure it shows inline."""

import json
import shutil
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]


def _stages() -> dict:
    return yaml.safe_load((REPO / "dvc.yaml").read_text())["stages"]


def _outs(stage) -> list[str]:
    return [o if isinstance(o, str) else next(iter(o)) for o in stage.get("outs", [])]


def test_no_notebook_stage_writes_data_or_runs():
    """Training data and checkpoints come from CLI stages: a notebook stage measures and draws."""
    bad = {name: [o for o in _outs(s) if o.split("/")[0] in ("data", "runs")]
           for name, s in _stages().items() if "roboagent-study notebook" in str(s.get("cmd", s.get("do", {})))}
    assert not {k: v for k, v in bad.items() if v}, bad


def test_augment_stage_is_the_cli_and_resumes():
    stages = _stages()
    augment = stages["augment"]
    assert augment["cmd"].split()[:4] == ["roboagent-study", "augment", "data/roboset_sim", "data/augmented"]
    assert augment["outs"] == [{"data/augmented": {"persist": True}},   # the run log: outside the data, times only
                               {"results/timings/augment.json": {"cache": False, "persist": True}}]
    assert augment["cmd"].split()[-2:] == ["--timings", "results/timings/augment.json"]
    assert not [s for s in stages.values() for d in s.get("deps", []) if "timings" in str(d)], \
        "no stage depends on a timing file: a re-run's new wall times must re-run nothing"
    report = stages["augmentation_report"]
    assert report["cmd"] == "roboagent-study notebook 02_augmentation" and "data/augmented" in report["deps"]
    assert {o for o in _outs(report) if o.startswith("results/augmentation/")} >= {
        "results/augmentation/details.json", "results/augmentation/rows.json", "results/augmentation/gallery.npz",
        "results/augmentation/augmentation.png", "results/augmentation/mask_quality.png"}
    assert report["metrics"] == [{"results/augmentation/metrics.json": {"cache": False}}]


def _repo(tmp_path) -> Path:
    """A copy of the notebooks and params.yaml at the smoke scale (the gallery on the measured task)."""
    root = tmp_path / "repo"
    shutil.copytree(REPO / "notebooks", root / "notebooks", symlinks=True)   # notebooks/executed: a link
    params = (REPO / "params.yaml").read_text().replace("\nscale: default", "\nscale: smoke", 1)
    (root / "params.yaml").write_text(params.replace("gallery_task: pick_bowl_table", "gallery_task: pick_butter_drawer"))
    return root


@pytest.mark.slow  # records one demonstration, measures and draws (about a minute)
def test_notebook_reads_the_stage_log_and_fills_a_paragraph_above_every_figure(tmp_path, monkeypatch):
    from roboagent_study.notebooks import run_notebook

    root = _repo(tmp_path)
    monkeypatch.chdir(root)
    monkeypatch.setenv("MUJOCO_GL", "egl")
    monkeypatch.delenv("ROBOAGENT_SCALE", raising=False)
    with pytest.raises(Exception, match=r"timings/augment.json is missing: the augment stage"):
        run_notebook("02_augmentation")   # no data set: refused before any measuring
    log = [{"frames": 90, "seconds": 20.0, "workers": 2, "written": 3, "at": "t0"},
           {"frames": 30, "seconds": 4.0, "workers": 2, "written": 1, "at": "t1"}]   # a resumed run
    (root / "data" / "augmented").mkdir(parents=True)
    (root / "results" / "timings").mkdir(parents=True)
    (root / "results" / "timings" / "augment.json").write_text(json.dumps(log))
    nb = json.loads(run_notebook("02_augmentation").read_text())

    results = root / "results" / "augmentation"
    details, metrics, timing = (json.loads((results / f).read_text())
                                for f in ("details.json", "metrics.json", "timing.json"))
    assert timing["dataset_run"] == {"runs": 2, "written": 4, "frames": 120, "seconds": 24.0, "frames_per_s": 5.0}
    assert timing["dataset_frames_per_s"] == 5.0 and timing["frames_per_s"] > 0 and timing["rows"]
    # the measures hold no speed or time: a re-run writes the same bytes
    assert not {"frames_per_s", "dataset_run", "dataset_minutes", "dataset_frames_per_s"} & {*metrics, *details}
    assert all("frames_per_s" not in m for m in details["per_task"].values())
    assert not list((root / "data" / "augmented").rglob("*.h5")), "the notebook wrote training data"
    outputs = [o for c in nb["cells"] if c["cell_type"] == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    kinds = ["md" if "text/markdown" in o.get("data", {}) else "img" for o in outputs
             if {"text/markdown", "image/png"} & set(o.get("data", {}))]
    assert kinds == ["md", "md", "img", "md", "img"], kinds   # the data set's paragraph, then one per figure
    text = [" ".join(o["data"]["text/markdown"]) if isinstance(o["data"]["text/markdown"], list)
            else o["data"]["text/markdown"] for o in outputs if "text/markdown" in o.get("data", {})]
    assert "5.0 augmented frames per second" in text[0] and "2 logged run(s)" in text[0]
    assert f"**{metrics['robot_mask_iou']:.2f}**" in text[1] and f"**{metrics['object_mask_iou']:.2f}**" in text[1]
    from roboagent_study.augment.gallery import load_gallery

    gallery = load_gallery(results / "gallery.npz")
    assert f"frame {gallery['frame']} of `pick_butter_drawer`" in text[2]
    assert f"{len(gallery['background'])} background prompts" in text[2]
