"""Fixtures of the data-layer tests: tiny synthetic RoboSet trials and files."""

from __future__ import annotations

import hashlib
from pathlib import Path

import h5py
import numpy as np
import pytest
import torch

from roboagent_study.constants import CAMERAS, LANG_DIM
from roboagent_study.data.roboset import TrialData, trial_path, write_trials

torch.set_num_threads(1)  # the test machine's cores are shared

N_STEPS = 10
HW = (24, 40)
#: a distinct constant grey per camera, so tests can see which camera landed where
CAMERA_VALUE = {cam: 40 * (i + 1) for i, cam in enumerate(CAMERAS)}


def make_trial(key: int = 0, n: int = N_STEPS, hw: tuple[int, int] = HW, **attrs) -> TrialData:
    """A random trial (random stream ``key``) of ``n`` steps whose camera ``c`` images are CAMERA_VALUE[c] + step."""
    rng = np.random.default_rng(key)
    imgs = {}
    for cam in CAMERAS:
        base = np.full((n, *hw, 3), CAMERA_VALUE[cam], dtype=np.uint8)
        imgs[f"rgb_{cam}"] = base + np.arange(n, dtype=np.uint8)[:, None, None, None]
        imgs[f"d_{cam}"] = rng.uniform(0.2, 3.0, size=(n, *hw)).astype(np.float32)
    return TrialData(
        ctrl_arm=rng.normal(size=(n, 7)),
        ctrl_ee=(rng.uniform(size=(n, 1)) > 0.5).astype(np.float32),
        qp_arm=rng.normal(size=(n, 7)),
        qv_arm=rng.normal(size=(n, 7)),
        qp_ee=rng.uniform(size=n),
        qv_ee=rng.normal(size=n),
        time=np.arange(n) / 5.0,
        pose_ee=rng.normal(size=(n, 7)),
        solved=1.0,
        attrs=dict(attrs),
        **imgs,
    )


@pytest.fixture
def trial_factory():
    return make_trial


def fake_embed(sentences):
    """Deterministic unit vectors from a sentence hash: dataset tests need no language model."""
    out = []
    for s in sentences:
        seed = int.from_bytes(hashlib.sha1(s.encode()).digest()[:4], "little")
        v = np.random.default_rng(seed).normal(size=LANG_DIM).astype(np.float32)
        out.append(v / np.linalg.norm(v))
    return np.stack(out) if out else np.zeros((0, LANG_DIM), np.float32)


@pytest.fixture
def synthetic_root(tmp_path: Path) -> Path:
    """3 trials of 10 steps, 24x40 images, in two files of the RoboSet folder layout.

    baking_prep/Slide_Open_Drawer/scene_1/...: Trial0, Trial1 of "slide_open_drawer"
    baking_prep/Pick_Butter/scene_2/...:       Trial0 of "pick_butter"
    """
    root = tmp_path / "roboset"
    common = {"activity": "baking_prep", "generator": "test"}
    write_trials(
        trial_path(root, "baking_prep", "slide_open_drawer", 1, stamp="20240101-000000"),
        [make_trial(s, seed=s, augmented=False, skill="Slide-Open", scene=1) for s in (0, 1)],
        {**common, "task_name": "slide_open_drawer", "instruction": "Slide open drawer"},
    )
    write_trials(
        trial_path(root, "baking_prep", "pick_butter", 2, stamp="20240101-000001"),
        [make_trial(2, seed=2, augmented=False, skill="Pick", scene=2)],
        {**common, "task_name": "pick_butter", "instruction": "Pick butter from the drawer"},
    )
    return root


@pytest.fixture
def embed():
    return fake_embed


def write_real_layout_file(path: Path, n_trials: int = 2, n: int = 42, hw=(12, 20)) -> Path:
    """A file as the real RoboSet logger writes it, built with h5py directly.

    No attributes at all (the task is only in the folder name), the final action NaN, qp_ee
    stored (N, 1), depth as uint16, and no derived/ group in the second trial.
    """
    rng = np.random.default_rng(7)
    path.parent.mkdir(parents=True, exist_ok=True)
    with h5py.File(path, "w") as f:
        for k in range(n_trials):
            g = f.create_group(f"Trial{k}")
            ctrl_arm = rng.normal(size=(n, 7))
            ctrl_ee = rng.uniform(size=(n, 1))
            ctrl_arm[-1] = np.nan  # the logger's final action
            ctrl_ee[-1] = np.nan
            data = {
                "ctrl_arm": ctrl_arm, "ctrl_ee": ctrl_ee, "qp_arm": rng.normal(size=(n, 7)),
                "qv_arm": rng.normal(size=(n, 7)), "qp_ee": rng.uniform(size=(n, 1)),
                "qv_ee": rng.normal(size=n), "time": 1.7e9 + np.arange(n) / 5.0,
                "tau_arm": rng.normal(size=(n, 7)),
            }
            for key, arr in data.items():
                g.create_dataset(f"data/{key}", data=arr, compression="gzip", compression_opts=4)
            for cam in CAMERAS:
                g.create_dataset(f"data/rgb_{cam}", data=rng.integers(0, 255, (n, *hw, 3), dtype=np.uint8),
                                 compression="gzip", compression_opts=4)
                g.create_dataset(f"data/d_{cam}", data=rng.integers(0, 4000, (n, *hw), dtype=np.uint16),
                                 compression="gzip", compression_opts=4)
            if k == 0:
                g.create_dataset("derived/pose_ee", data=rng.normal(size=(n, 7)))
            g.create_dataset("config/solved", data=np.float16(1.0))
    return path


@pytest.fixture
def real_file(tmp_path: Path) -> Path:
    """``baking_prep/Slide_Open_Drawer/scene_1/baking_prep_open_drawer_scene_1_<stamp>.h5``."""
    return write_real_layout_file(
        tmp_path / "real" / "baking_prep" / "Slide_Open_Drawer" / "scene_1"
        / "baking_prep_open_drawer_scene_1_20230306-133405.h5"
    )
