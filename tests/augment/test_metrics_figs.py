"""Metric functions on hand-made masks, and the augmentation figures from saved tables."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

from roboagent_study.analysis.augmentation_figs import fig_augmentation, fig_mask_quality
from roboagent_study.augment.gallery import load_gallery, make_gallery, save_gallery
from roboagent_study.augment.metrics import mask_iou, robot_preservation, summarise, temporal_consistency


def test_mask_iou_and_preservation():
    a = np.zeros((4, 4), bool)
    b = np.zeros((4, 4), bool)
    a[:2] = True
    b[1:3] = True
    assert mask_iou(a, b) == pytest.approx(1 / 3)
    assert np.isnan(mask_iou(np.zeros((2, 2), bool), np.zeros((2, 2), bool)))
    img = np.zeros((4, 4, 3), np.uint8)
    aug = img.copy()
    aug[0, 0] = 9
    assert robot_preservation(img, aug, a) == pytest.approx(7 / 8)


def test_temporal_consistency_sees_flicker():
    orig = np.zeros((3, 8, 8, 3), np.uint8)
    painted = np.zeros((3, 8, 8), bool)
    painted[:, 2:6, 2:6] = True
    steady = orig.copy()
    steady[painted] = 100
    flicker = steady.copy()
    flicker[1][painted[1]] = 200
    s, f = temporal_consistency(orig, steady, painted), temporal_consistency(orig, flicker, painted)
    assert s["mask_iou"] == 1.0 and s["color_change"] == 0.0
    assert f["color_change"] == pytest.approx(100.0) and f["color_change_original"] == 0.0


def test_summary_is_computed_from_rows():
    rows = {"masks": [{"camera": "left", "robot_iou": 0.9, "object_iou": 0.5},
                      {"camera": "wrist", "robot_iou": 0.7, "object_iou": float("nan")}],
            "copies": [{"camera": "left", "robot_preservation": 1.0, "temporal_mask_iou": 0.8,
                        "color_change": 1.0, "color_change_original": 0.5}],
            "timing": [{"frames": 10, "copies": 2, "analyse_s": 1.0, "paint_s": 3.0}]}
    s = summarise(rows)
    assert s["robot_mask_iou"] == pytest.approx(0.8) and s["object_mask_iou"] == pytest.approx(0.5)
    assert s["robot_mask_iou_per_camera"] == {"left": 0.9, "wrist": 0.7}
    assert s["frames_per_s"] == pytest.approx(5.0)


def test_gallery_round_trip_and_figures(recorded, backends, cfg, tmp_path):
    trial, _ = recorded
    g = make_gallery(trial.slice_steps(0, 4), cfg, backends, "g", frame=3, cameras=("left", "wrist"),
                     background_prompts=["blue tiles", "fruits on a table"], object_prompts=["a red ceramic bowl"])
    back = load_gallery(save_gallery(tmp_path / "gallery.npz", g))
    assert [p for p, _ in back["background"]] == ["blue tiles", "fruits on a table"]
    assert np.array_equal(back["object"][0][1]["wrist"], g["object"][0][1]["wrist"])
    assert not np.array_equal(back["background"][0][1]["left"], back["original"]["left"])
    fig = fig_augmentation(back)
    assert isinstance(fig, Figure) and len(fig.axes) == (2 * 2) * 3   # (mode x camera) rows, 1 + 2 columns
    fig.savefig(tmp_path / "aug.png")
    fig2 = fig_mask_quality([{"camera": "left", "robot_iou": 0.99, "object_iou": 0.6}])
    fig2.savefig(tmp_path / "iou.pdf")
    with pytest.raises(ValueError, match="top"):
        fig_augmentation(back, cameras=["top"])
    with pytest.raises(ValueError, match="frame 9"):
        make_gallery(trial.slice_steps(0, 4), cfg, backends, "g", frame=9)
    assert make_gallery(trial.slice_steps(0, 4), cfg, backends, "g", object_prompts=["a banana"],
                        background_prompts=["blue tiles"])["frame"] in range(4)
