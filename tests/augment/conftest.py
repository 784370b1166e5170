"""Fixtures of the augmentation tests: one short recorded demonstration with its ground truth.

The recording (pick butter from the drawer, 64 x 112 images, about 30 steps) is made once per
session; the simulator's segmentation in it is used only to *measure* the augmenter's masks.
"""

from __future__ import annotations

import os

import pytest
import torch

os.environ.setdefault("MUJOCO_GL", "egl")
torch.set_num_threads(1)  # the test machine's cores are shared

HW = (64, 112)
TASK = "pick_butter_drawer"


@pytest.fixture(scope="session")
def recorded():
    """(trial, ground truth) of one expert demonstration."""
    from roboagent_study.augment.measure import record_episode

    return record_episode(TASK, seed=0, image_hw=HW)


@pytest.fixture(scope="session")
def cfg():
    from roboagent_study.augment.config import AugmentConfig

    return AugmentConfig(n=3, modes=("object", "background", "both"), workers=1)


@pytest.fixture(scope="session")
def backends(cfg):
    from roboagent_study.augment.pipeline import make_backends

    return make_backends(cfg)


@pytest.fixture(scope="session")
def analysis(recorded, backends, cfg):
    from roboagent_study.augment.pipeline import analyse_trial

    return analyse_trial(recorded[0], backends, cfg)
