"""The whole augmenter on one recorded demonstration: behaviour untouched, seeded, consistent."""

from __future__ import annotations

import os

import h5py
import numpy as np
import pytest

from roboagent_study.augment.config import AugmentConfig
from roboagent_study.augment.metrics import framewise_iou, measure_trial, robot_preservation, summarise
from roboagent_study.augment.pipeline import augment_copy, plan_copy
from roboagent_study.augment.runner import augment_dataset, output_path
from roboagent_study.constants import CAMERAS
from roboagent_study.data.roboset import (
    ATTR_AUGMENTED,
    ATTR_PROMPT,
    ATTR_SOURCE_TRAJECTORY,
    ATTR_TRAJECTORY_ID,
    iter_trials,
    read_trial,
    write_trials,
)

BEHAVIOUR = ("ctrl_arm", "ctrl_ee", "qp_arm", "qv_arm", "qp_ee", "qv_ee", "time", "pose_ee",
             *(f"d_{c}" for c in CAMERAS))
#: Mean object-mask IoU (cameras where the butter is visible) must reach. Measured on this
#: recording: 0.79 (left) and 0.71 (wrist); an object mask from a wrong prompt point (the table,
#: the drawer) scores below 0.1.
MIN_OBJECT_IOU = 0.5


@pytest.fixture(scope="module")
def copies(recorded, analysis, backends, cfg):
    trial, _ = recorded
    return [augment_copy(trial, analysis, backends, cfg, "traj0", k) for k in range(3)]


def test_behaviour_is_byte_identical(recorded, copies):
    trial, _ = recorded
    for res in copies:
        for key in BEHAVIOUR:
            a, b = getattr(trial, key), getattr(res.trial, key)
            assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes(), key
        assert any((res.trial.rgb(c) != trial.rgb(c)).any() for c in CAMERAS), res.plan


def test_modes_paint_what_they_say(recorded, analysis, copies):
    trial, truth = recorded
    by_mode = {r.plan.mode: r for r in copies}
    assert set(by_mode) == {"object", "background", "both"}
    for cam, tr in analysis.cameras.items():
        obj_painted = by_mode["object"].painted[cam]
        assert not (obj_painted & ~tr.obj).any()          # object mode paints the object only
        bg = by_mode["background"].painted[cam]
        assert not (bg & tr.obj).any() and not (bg & tr.robot).any()
        assert not (by_mode["both"].painted[cam] & tr.robot).any()
    # "both" repaints the object and background regions; each mode repaints a good share
    both = by_mode["both"].painted
    assert sum((both[c] & analysis.cameras[c].obj).sum() for c in CAMERAS) > 0
    assert sum((both[c] & ~analysis.cameras[c].obj).sum() for c in CAMERAS) > 0
    assert sum(by_mode["background"].painted[c].sum() for c in CAMERAS) > 0.1 * trial.rgb_left.size / 3


def test_robot_pixels_are_preserved(recorded, copies):
    trial, truth = recorded
    for res in copies:
        for cam in CAMERAS:
            p = robot_preservation(trial.rgb(cam), res.trial.rgb(cam), truth.robot(cam))
            assert p >= 0.99, (res.plan.mode, cam, p)


def test_object_mask_finds_the_butter(recorded, analysis):
    _, truth = recorded
    ious = []
    for cam, tr in analysis.cameras.items():
        ious += framewise_iou(tr.obj, truth.object(cam), min_pixels=10)
    assert len(ious) >= 20 and np.mean(ious) >= MIN_OBJECT_IOU, np.mean(ious)


def test_same_seed_same_augmentation(recorded, analysis, backends, cfg, copies):
    trial, _ = recorded
    again = augment_copy(trial, analysis, backends, cfg, "traj0", 1)
    for c in CAMERAS:
        assert np.array_equal(again.trial.rgb(c), copies[1].trial.rgb(c))
    other = augment_copy(trial, analysis, backends, AugmentConfig(**{**cfg.to_dict(), "seed": 7}), "traj0", 1)
    assert any(not np.array_equal(other.trial.rgb(c), copies[1].trial.rgb(c)) for c in CAMERAS)
    # the plan is a function of (seed, trajectory, copy) alone; copies of one trajectory differ
    assert plan_copy(cfg, "traj0", 1) == copies[1].plan
    assert len({r.plan.prompt for r in copies}) == 3


def test_background_choice_is_consistent_through_time(recorded, copies):
    trial, _ = recorded
    res = next(r for r in copies if r.plan.mode == "background")
    for cam in ("left", "right", "top"):  # fixed cameras: the background does not move
        p = res.painted[cam]
        ious = [np.logical_and(p[t], p[t + 1]).sum() / max(np.logical_or(p[t], p[t + 1]).sum(), 1)
                for t in range(len(p) - 1)]
        assert np.mean(ious) > 0.8, (cam, np.mean(ious))
        both = p[:-1] & p[1:]
        change = np.abs(res.trial.rgb(cam)[1:].astype(int) - res.trial.rgb(cam)[:-1])[both].mean()
        assert change < 2.0, (cam, change)   # the same texture on the same surface, frame to frame


def test_metrics_rows_and_summary(recorded, backends, cfg):
    trial, truth = recorded
    rows = measure_trial(trial, truth, cfg, backends, "traj0", copies=[0], task="pick_butter_drawer")
    s = summarise(rows)
    assert s["robot_mask_iou"] > 0.98 and 0 < s["object_mask_iou"] <= 1
    assert set(s["robot_mask_iou_per_camera"]) == set(CAMERAS)
    assert s["robot_preservation"] > 0.99 and s["frames_per_s"] > 0
    assert all(r["task"] == "pick_butter_drawer" for r in rows["masks"] + rows["copies"])


def test_runner_writes_marked_copies_resumes_and_skips_augmented(recorded, tmp_path):
    trial, _ = recorded
    short = trial.slice_steps(0, 6)
    short.attrs.pop(ATTR_TRAJECTORY_ID)   # as a real RoboSet file: the id is the file path + trial
    src_root = tmp_path / "in"
    src = write_trials(src_root / "act" / "Pick_Butter" / "scene_1" / "demo.h5", [short], {"task_name": "pick_butter"})
    cfg = AugmentConfig(n=2, workers=1)
    log = tmp_path / "timings" / "augment.json"                      # outside the data: timings only
    s1 = augment_dataset(src_root, src_root, cfg, progress=False, log=log)   # beside the originals
    outs = [output_path(src, src_root, src_root, cfg, k) for k in range(2)]
    assert s1.written == outs and s1.frames == 12 and s1.frames_per_s > 0
    for k, p in enumerate(outs):
        back = read_trial(p)
        assert back.attrs[ATTR_AUGMENTED] is True
        assert back.attrs[ATTR_PROMPT] in cfg.prompts + cfg.object_prompts
        assert back.attrs[ATTR_SOURCE_TRAJECTORY] == "act/Pick_Butter/scene_1/demo.h5:Trial0"
        assert back.attrs[ATTR_TRAJECTORY_ID].endswith(f"#aug{k:02d}")
        for key in BEHAVIOUR:
            assert getattr(back, key).tobytes() == getattr(short, key).tobytes(), key
    assert not [f for f in os.listdir(outs[0].parent) if f.endswith(".tmp")]   # atomic writes
    from roboagent_study.augment.runner import throughput
    speed = throughput(log)                       # logged beside the data, across resumed runs
    assert speed["frames"] == 12 and speed["runs"] == 1 and speed["frames_per_s"] > 0
    assert [p.name for p in src_root.rglob("*.json")] == ["augment_settings.json"]   # no timings in the data
    mtimes = [p.stat().st_mtime_ns for p in outs]
    s2 = augment_dataset(src_root, src_root, cfg, progress=False, log=log)   # resumes: nothing left to do
    assert s2.written == [] and s2.skipped == 1 and s2.inputs == 1  # outputs are not inputs
    assert [p.stat().st_mtime_ns for p in outs] == mtimes
    outs[1].unlink()                                                 # an interrupted run
    s3 = augment_dataset(src_root, src_root, cfg, progress=False)
    assert s3.written == [outs[1]]
    with h5py.File(outs[1]) as f:
        assert f.attrs[ATTR_AUGMENTED]
    assert len(list(iter_trials(outs[1]))) == 1
    other = AugmentConfig(n=2, workers=1, seed=7)                    # other settings: nothing is kept
    s4 = augment_dataset(src_root, src_root, other, progress=False, log=log)
    assert s4.written == outs and s4.skipped == 0
    # the log describes the outputs there now: the repaint's run only (the stage's record, the report's time)
    assert throughput(log) == {**throughput(log), "runs": 1, "frames": 12}
    with pytest.raises(ValueError, match="must lie outside the output folder"):
        augment_dataset(src_root, src_root, other, progress=False, log=src_root / "log.json")
    assert augment_dataset(src_root, src_root, other, progress=False).written == []
    fewer = augment_dataset(src_root, src_root, AugmentConfig(n=1, workers=1, seed=7), progress=False)
    assert fewer.written == [] and not outs[1].exists() and outs[0].exists()   # copies beyond n go
    from roboagent_study.augment.runner import selected
    rels = [f"task/scene_{i}/demo_{i}.h5" for i in range(400)]
    half, quarter = {r for r in rels if selected(r, 0.5)}, {r for r in rels if selected(r, 0.25)}
    assert quarter <= half and 150 < len(half) < 250 and 60 < len(quarter) < 140   # nested, about right
    gone = augment_dataset(src_root, src_root, AugmentConfig(n=1, workers=1, seed=7, fraction=1e-9), progress=False)
    assert gone.written == [] and not outs[0].exists()          # a file left out keeps no copies
    empty = augment_dataset(src_root, tmp_path / "none", AugmentConfig(n=0, workers=1), progress=False)
    assert empty.written == [] and not (tmp_path / "none").exists()


def test_copies_of_a_recollected_demonstration_are_painted_again(recorded, tmp_path):
    trial, _ = recorded
    first = trial.slice_steps(0, 5)
    first.attrs.pop(ATTR_TRAJECTORY_ID)
    src_root, out_root = tmp_path / "in", tmp_path / "out"
    src = write_trials(src_root / "act" / "Pick_Butter" / "scene_1" / "demo.h5", [first], {"task_name": "pick_butter"})
    cfg = AugmentConfig(n=1, workers=1)
    assert len(augment_dataset(src_root, out_root, cfg, progress=False).written) == 1
    assert augment_dataset(src_root, out_root, cfg, progress=False).written == []   # unchanged: kept
    again = trial.slice_steps(1, 6)   # same name and length, another demonstration
    again.attrs.pop(ATTR_TRAJECTORY_ID)
    write_trials(src, [again], {"task_name": "pick_butter"})
    redone = augment_dataset(src_root, out_root, cfg, progress=False)
    assert redone.written == [output_path(src, src_root, out_root, cfg, 0)]
    assert read_trial(redone.written[0]).qp_arm.tobytes() == again.qp_arm.tobytes()


def test_trials_without_depth_are_augmented_too(recorded, backends, cfg):
    """Without depth the robot mask skips the occlusion test, the object is grown from the
    prompt pixel and background choices are matched in the image."""
    import dataclasses

    from roboagent_study.augment.pipeline import analyse_trial

    trial, truth = recorded
    flat = dataclasses.replace(trial.slice_steps(0, 4), **{f"d_{c}": None for c in CAMERAS})
    analysis = analyse_trial(flat, backends, cfg)
    for k in range(3):
        res = augment_copy(flat, analysis, backends, cfg, "flat", k)
        assert any(res.painted[c].any() for c in CAMERAS)
        for cam in CAMERAS:
            assert robot_preservation(flat.rgb(cam), res.trial.rgb(cam), truth.robot(cam)[:4]) >= 0.97
