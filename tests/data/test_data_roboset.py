"""The HDF5 schema: writer -> reader round trip, layout, naming, atomicity, corrupt files."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from roboagent_study.constants import CAMERAS
from roboagent_study.data import roboset as rs
from roboagent_study.data.roboset import (
    RoboSetFormatError,
    TrialData,
    infer_task_from_path,
    iter_trials,
    read_file_attrs,
    read_trial,
    trial_path,
    trim_trailing_nan,
    write_trials,
)

ARRAYS = ("ctrl_arm", "ctrl_ee", "qp_arm", "qv_arm", "qp_ee", "qv_ee", "time", "pose_ee",
          *(f"rgb_{c}" for c in CAMERAS), *(f"d_{c}" for c in CAMERAS))


def test_round_trip_preserves_arrays_dtypes_and_attrs(tmp_path, trial_factory):
    trials = [trial_factory(s, task_name="pick_butter", seed=s, augmented=bool(s % 2), prompt="fruit")
              for s in range(3)]
    trials[2].solved = 0.0
    path = write_trials(tmp_path / "a.h5", trials, {"scene": 3, "instruction": "Pick butter"})

    back = list(iter_trials(path))
    assert len(back) == 3
    for orig, got in zip(trials, back):
        for name in ARRAYS:
            np.testing.assert_array_equal(getattr(got, name), getattr(orig, name), err_msg=name)
            assert getattr(got, name).dtype == getattr(orig, name).dtype, name
        assert got.solved == orig.solved
        # file-root attributes overlaid by the trial's, with Python types
        assert got.attrs["scene"] == 3 and got.attrs["instruction"] == "Pick butter"
        assert got.attrs["seed"] == orig.attrs["seed"] and isinstance(got.attrs["seed"], int)
        assert got.attrs["augmented"] is orig.attrs["augmented"]
    assert back[1].actions.shape == (10, 8)
    np.testing.assert_array_equal(read_trial(path, 2).ctrl_arm, trials[2].ctrl_arm)
    np.testing.assert_array_equal(read_trial(path, "Trial1").qp_arm, trials[1].qp_arm)
    assert read_file_attrs(path)["scene"] == 3


def test_file_layout_matches_roboset(tmp_path, trial_factory):
    path = write_trials(tmp_path / "a.h5", [trial_factory(0)])
    with h5py.File(path, "r") as f:
        assert list(f.keys()) == ["Trial0"]
        g = f["Trial0"]
        for key in rs.REQUIRED_KEYS + rs.RECOMMENDED_KEYS + ("derived/pose_ee", "config/solved"):
            assert key in g, key
        assert g["config/solved"].dtype == np.float16 and g["config/solved"].shape == ()
        img = g["data/rgb_top"]
        assert img.shape == (10, 24, 40, 3) and img.dtype == np.uint8
        assert img.chunks == (1, 24, 40, 3)  # one frame per chunk
        assert img.compression == "gzip" and img.compression_opts == 4
        assert g["data/ctrl_arm"].compression == "gzip"
        assert g["data/ctrl_ee"].shape == (10, 1) and g["data/qp_ee"].shape == (10,)
        assert g["data/d_left"].dtype == np.uint16


def test_depth_float_metres_become_uint16_millimetres(trial_factory):
    t = trial_factory(0)
    d = np.array([[[0.5, 1.2344], [np.nan, -1.0]]], dtype=np.float32)
    one = TrialData(**{**vars(trial_factory(0, n=1, hw=(2, 2))), "d_left": d})
    assert one.d_left.dtype == np.uint16
    np.testing.assert_array_equal(one.d_left, [[[500, 1234], [0, 0]]])
    assert t.d_left.dtype == np.uint16


def test_trialdata_rejects_inconsistent_shapes(trial_factory):
    t = trial_factory(0)
    with pytest.raises(ValueError, match=r"qp_arm should have shape \(10, 7\)"):
        TrialData(**{**vars(t), "qp_arm": np.zeros((9, 7))})
    with pytest.raises(ValueError, match="rgb_top should be uint8"):
        TrialData(**{**vars(t), "rgb_top": t.rgb_top.astype(np.float32)})
    with pytest.raises(ValueError, match="other cameras"):
        TrialData(**{**vars(t), "rgb_wrist": np.zeros((10, 8, 8, 3), np.uint8)})


def test_trim_trailing_nan_drops_only_the_tail(trial_factory):
    t = trial_factory(0)
    t.ctrl_arm[-1] = np.nan
    t.ctrl_ee[-2] = np.nan
    trimmed = trim_trailing_nan(t)
    assert trimmed.num_steps == 8 and trimmed.rgb_left.shape[0] == 8
    assert np.isfinite(trimmed.actions).all()
    assert t.num_steps == 10  # the original is untouched


def test_trial_path_follows_roboset_convention(tmp_path):
    p = trial_path(tmp_path, "Baking Prep", "slide-open drawer", 1, stamp="20230101-120000")
    assert p == tmp_path / "baking_prep/Slide_Open_Drawer/scene_1/baking_prep_slide_open_drawer_scene_1_20230101-120000.h5"
    assert trial_path(tmp_path, "heat_soup", "pick_bowl", "scene_4", stamp="x").parent.name == "scene_4"
    with pytest.raises(ValueError, match="'kitchen'"):
        trial_path(tmp_path, "a", "b", "kitchen")


@pytest.mark.parametrize(
    ("rel", "known", "expected"),
    [
        # real RoboSet: the task folder names the task, the file name says less
        ("baking_prep/Slide_Open_Drawer/scene_1/baking_prep_open_drawer_scene_1_2023.h5",
         ["slide_open_drawer", "pick_butter"], "slide_open_drawer"),
        # a deeper layout: still found among the parents
        ("baking_prep/Slide_Open_Drawer/scene_1/extra/x_scene_1.h5", ["Slide-Open Drawer"], "Slide-Open Drawer"),
        # no folder match: the file's task part ends with a known name (the longest wins)
        ("flat/baking_prep_place_butter_scene_2_2023.h5", ["butter", "place_butter"], "place_butter"),
        # fallback: nothing known matches -> the Task_Name folder above scene_k
        ("baking_prep/Wipe_Counter/scene_3/baking_prep_wipe_scene_3_1.h5", ["pick_butter"], "wipe_counter"),
        # fallback without a scene folder: the file name before _scene_
        ("flat/heat_soup_pick_bowl_scene_2_2023.h5", None, "heat_soup_pick_bowl"),
    ],
)
def test_infer_task_from_path(tmp_path, rel, known, expected):
    assert infer_task_from_path(tmp_path / rel, known) == expected


def test_atomic_write_leaves_no_partial_file(tmp_path, trial_factory):
    target = tmp_path / "set.h5"
    good = trial_factory(0)
    bad = trial_factory(1, note=None)  # None cannot be stored: raises after Trial0 is written
    with pytest.raises(ValueError, match="'note'"):
        write_trials(target, [good, bad])
    assert list(tmp_path.iterdir()) == []  # neither the target nor a temporary file

    write_trials(target, [good])
    before = target.read_bytes()
    with pytest.raises(TypeError):
        write_trials(target, [good, "not a trial"])
    assert target.read_bytes() == before  # the old file survives a failed rewrite
    assert sorted(p.name for p in tmp_path.iterdir()) == ["set.h5"]


def test_truncated_file_error_names_it(tmp_path, trial_factory):
    path = write_trials(tmp_path / "cut.h5", [trial_factory(0), trial_factory(1)])
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(RoboSetFormatError, match="cut.h5"):
        read_trial(path, 0)
    with pytest.raises(FileNotFoundError, match="nope.h5"):
        read_trial(tmp_path / "nope.h5")


def test_missing_keys_are_listed_by_name(tmp_path, trial_factory):
    path = write_trials(tmp_path / "a.h5", [trial_factory(0)])
    with h5py.File(path, "a") as f:
        del f["Trial0/data/qp_arm"], f["Trial0/data/rgb_top"]
    with pytest.raises(RoboSetFormatError, match=r"a\.h5:Trial0: missing keys: data/qp_arm, data/rgb_top"):
        read_trial(path)


def test_reading_without_images_skips_them(tmp_path, trial_factory):
    path = write_trials(tmp_path / "a.h5", [trial_factory(0)])
    t = read_trial(path, load_images=False, load_depth=False)
    assert t.rgb_left is None and t.d_left is None and t.image_hw is None
    assert t.qp_arm.shape == (10, 7)
