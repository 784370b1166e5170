"""The augment stage's DVC metrics are its headline scalars; the nested rest is a detail file."""

import numpy as np

from roboagent_study.augment.metrics import jsonable, split_headline


def test_split_headline_keeps_scalars_and_moves_the_nested_rest():
    metrics = {"robot_mask_iou": np.float64(0.99), "object_mask_iou": None, "frames_per_s": 30.0,
               "dataset_frames": 100, "robot_mask_iou_per_camera": {"left": 1.0},
               "per_task": {"pick": {"robot_mask_iou": 0.9}}, "dataset_run": {"seconds": 2.0},
               "config": {"modes": ["object"]}}
    headline, details = split_headline(jsonable(metrics))
    assert headline == {"robot_mask_iou": 0.99, "object_mask_iou": None, "frames_per_s": 30.0, "dataset_frames": 100}
    assert set(details) == {"robot_mask_iou_per_camera", "per_task", "dataset_run", "config"}
    assert {**headline, **details} == jsonable(metrics)   # nothing lost


def test_split_timings_moves_every_speed_out_of_the_measures():
    from roboagent_study.augment.metrics import split_timings

    metrics = {"robot_mask_iou": 0.99, "frames_per_s": 30.0, "dataset_frames": 100, "dataset_minutes": 0.5,
               "dataset_run": {"seconds": 2.0}, "per_task": {"pick": {"robot_mask_iou": 0.9, "frames_per_s": 3.0}}}
    measures, timings = split_timings(metrics)
    assert measures == {"robot_mask_iou": 0.99, "dataset_frames": 100, "per_task": {"pick": {"robot_mask_iou": 0.9}}}
    assert timings == {"frames_per_s": 30.0, "dataset_minutes": 0.5, "dataset_run": {"seconds": 2.0},
                       "per_task": {"pick": {"frames_per_s": 3.0}}}
