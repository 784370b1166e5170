"""Scripted collection writes valid RoboSet files that the loader reads; reruns resume."""

import json
from pathlib import Path

import numpy as np
import pytest

from roboagent_study.data.collect import CollectConfig, collect, demo_seed, plan_units
from roboagent_study.data.dataset import RoboSetDataset
from roboagent_study.data.roboset import find_files, iter_named_trials, read_file_attrs
from roboagent_study.data.validate import validate_path


@pytest.fixture(scope="module")
def collected(tmp_path_factory):
    out = tmp_path_factory.mktemp("roboset")
    cfg = CollectConfig(out=str(out), tasks=["plunge_toaster", "slide_open_drawer_l2r"], demos_per_task=1,
                        scenes=[1], image_size=(24, 40), depth=True, workers=1)
    summary = collect(cfg, progress=False, timings=out.parent / f"{out.name}_timings" / "collect.json")
    return cfg, summary


def test_collect_writes_the_roboset_layout(collected):
    cfg, summary = collected
    files = find_files(cfg.out)
    assert len(files) == 2 and summary["demos_kept_now"] == 2
    assert {f.parts[-3] for f in files} == {"Plunge_Toaster", "Slide_Open_Drawer_L2r"}
    assert all(f.parent.name == "scene_1" for f in files)
    attrs = read_file_attrs(files[0])
    assert attrs["instruction"] and attrs["skill"] and attrs["scene"] == 1
    _, trial = next(iter_named_trials(files[0]))
    n = trial.num_steps
    assert trial.rgb_top.shape == (n, 24, 40, 3) and trial.d_top.shape == (n, 24, 40)
    assert np.isnan(trial.ctrl_arm[-1]).all(), "the last action is NaN, as the real logger records it"
    assert np.isfinite(trial.ctrl_arm[:-1]).all() and trial.solved == 1.0
    report = validate_path(cfg.out)
    assert report.ok, report.summary()
    record = json.loads((Path(cfg.out) / "collect_summary.json").read_text())
    assert record["files"] == 2 and record["demos_kept"] == 2
    assert record["per_task"] == {t: {"kept": 1, "failed": summary["per_task"][t]["failed"]} for t in cfg.tasks}
    # the data's record is a function of the settings: no time, speed or call counts (those go to the
    # timing file), and not where the folder is
    assert not [k for k in record if k.endswith("_now") or "wall" in k or "minute" in k]
    assert "out" not in record["config"] and "workers" not in record["config"]
    timing = json.loads((Path(cfg.out).parent / f"{Path(cfg.out).name}_timings" / "collect.json").read_text())
    assert timing["wall_s_now"] > 0 and timing["demos_kept_now"] == 2 and timing["units_written_now"] == 2


def test_collect_resumes(collected):
    cfg, _ = collected
    before = (Path(cfg.out) / "collect_summary.json").read_bytes()
    again = collect(cfg, progress=False)
    assert again["units_skipped_existing"] == 2 and again["demos_kept_now"] == 0
    # a resumed call describes the same dataset: the record reads the counts back from the files
    assert (Path(cfg.out) / "collect_summary.json").read_bytes() == before


def test_loader_reads_collected_demos(collected):
    cfg, _ = collected
    ds = RoboSetDataset(cfg.out, split="all", embed_fn=lambda ss: np.ones((len(ss), 384), np.float32) / np.sqrt(384))
    sample = ds[0]
    assert sample["images"].shape == (4, 3, 24, 40) and sample["actions"].shape[-1] == 8
    assert set(ds.task_names) == {"plunge_toaster", "slide_open_drawer_l2r"}


def test_seeds_are_training_seeds_and_stable():
    s = demo_seed("plunge_toaster", 1, 0, 0)
    assert 0 <= s < 1_000_000 and s == demo_seed("plunge_toaster", 1, 0, 0) != demo_seed("plunge_toaster", 1, 1, 0)


def test_pick_and_place_weighting(tmp_path):
    cfg = CollectConfig(out=str(tmp_path), demos_per_task=10, scenes=[1, 2])
    units = plan_units(cfg)
    per_task = {}
    for u in units:
        per_task[u.task] = per_task.get(u.task, 0) + u.n_demos
    assert per_task["pick_butter_drawer"] == 15 and per_task["plunge_toaster"] == 10
    from roboagent_study.sim.tasks import TASKS
    pp = sum(n for t, n in per_task.items() if TASKS[t].skill in ("Pick", "Place"))
    assert 0.35 < pp / sum(per_task.values()) < 0.45


def test_collect_tasks_name_the_registrys_sets_as_dollar_name():
    from roboagent_study.sim.tasks import ACTIVITIES, TRAIN_TASKS

    assert CollectConfig().tasks == list(TRAIN_TASKS) == CollectConfig(tasks="$train").tasks
    assert CollectConfig(tasks=["$heat_soup", "cap_jar"]).tasks == [*ACTIVITIES["heat_soup"], "cap_jar"]
    with pytest.raises(ValueError, match=r"unknown tasks \['train'\] in collect.tasks; .* or a set: .*'\$train'"):
        CollectConfig(tasks=["train"])


def test_bad_config_is_refused():
    with pytest.raises(ValueError, match="unknown tasks"):
        CollectConfig(tasks=["brew_coffee"])
    with pytest.raises(ValueError, match="L4"):
        CollectConfig(tasks=["l4_flap_open_oven"])
    with pytest.raises(ValueError, match="scenes"):
        CollectConfig(scenes=[11])
