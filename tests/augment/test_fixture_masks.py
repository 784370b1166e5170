"""Object masks of fixture tasks cover the part that moves (issue 17, point 7).

Prompted at the end-effector, the segmenter found only a drawer's or an oven door's handle
(object IoU ~0.02); the moving part is now found by its motion (``segment.moving_part_masks``).
Measured on seeds other than the one the thresholds were chosen on (seed 0).
"""

import numpy as np
import pytest

from roboagent_study.augment.config import AugmentConfig
from roboagent_study.augment.measure import record_episode
from roboagent_study.augment.metrics import mask_quality_rows
from roboagent_study.augment.pipeline import analyse_trial, make_backends

HW = (64, 112)


@pytest.fixture(scope="module", params=[("slide_open_drawer", 1), ("flap_open_oven", 1), ("slide_close_drawer", 2)],
                ids=lambda p: f"{p[0]}-seed{p[1]}")
def fixture_trial(request):
    task, seed = request.param
    return record_episode(task, seed=seed, image_hw=HW)


def _object_iou(trial, truth, cfg):
    analysis = analyse_trial(trial, make_backends(cfg), cfg)
    rows = mask_quality_rows(analysis, truth)
    return float(np.nanmean([r["object_iou"] for r in rows])), analysis


def test_fixture_masks_cover_the_moving_part(fixture_trial):
    trial, truth = fixture_trial
    cfg = AugmentConfig(n=1, workers=1)
    iou, analysis = _object_iou(trial, truth, cfg)
    assert iou >= 0.5, iou
    for cam, tr in analysis.cameras.items():
        assert not (tr.obj & tr.robot).any()  # never the robot


def test_prompted_fixture_masks_found_only_the_handle(fixture_trial):
    """The old path (the prompt point, no motion) on the same recording: the handle only."""
    trial, truth = fixture_trial
    iou, _ = _object_iou(trial, truth, AugmentConfig(n=1, workers=1, fixture_skills=()))
    assert iou < 0.2, iou


def test_fixture_skills_are_checked():
    with pytest.raises(ValueError, match="unknown fixture_skills"):
        AugmentConfig(fixture_skills=("Juggle",))
    with pytest.raises(ValueError, match="fixture_radius"):
        AugmentConfig(fixture_radius=0.0)
