"""The validator and the validate-data command: good data, real-layout data, broken data."""

from __future__ import annotations

import argparse

import h5py
import numpy as np

from roboagent_study.data.commands import add_commands
from roboagent_study.data.roboset import read_trial, write_trials
from roboagent_study.data.validate import validate_path


def _run_cli(argv):
    parser = argparse.ArgumentParser()
    add_commands(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.handler(args)


def test_synthetic_set_is_valid_and_summarised(synthetic_root):
    report = validate_path(synthetic_root)
    assert report.ok, report.errors
    assert (report.files, report.files_ok, report.trials, report.steps) == (2, 2, 3, 30)
    assert dict(report.tasks) == {"slide_open_drawer": 2, "pick_butter": 1}
    assert dict(report.image_sizes) == {(24, 40): 3}
    assert report.warnings == []
    text = report.summary()
    assert "trials: 3" in text and "steps: 30" in text and "24x40" in text and "status: OK" in text


def test_real_layout_file_passes_with_nan_warning(real_file):
    report = validate_path(real_file.parents[3])
    assert report.ok, report.errors
    assert report.trials == 2 and report.steps == 84
    assert report.nan_final_action == 2
    assert dict(report.tasks) == {"slide_open_drawer": 2}  # from the folder name
    assert any("NaN action" in w and real_file.name in w for w in report.warnings)
    assert any("1 of 2 trials lack key derived/pose_ee" in w for w in report.warnings)
    # the real layout also reads through the ordinary reader
    t = read_trial(real_file, 1)
    assert t.qp_ee.shape == (42,) and t.pose_ee is None and t.tau_arm.shape == (42, 7)


def test_truncated_file_is_an_error_naming_it(synthetic_root, tmp_path):
    path = next(synthetic_root.rglob("*pick_butter*.h5"))
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 3])
    report = validate_path(synthetic_root)
    assert not report.ok
    assert report.files == 2 and report.files_ok == 1
    assert len(report.errors) == 1 and path.name in report.errors[0]
    assert "status: FAILED" in report.summary()


def test_missing_keys_and_bad_shapes_are_listed(tmp_path, trial_factory):
    path = write_trials(tmp_path / "bad.h5", [trial_factory(0), trial_factory(1)])
    with h5py.File(path, "a") as f:
        del f["Trial0/data/qv_ee"], f["Trial0/data/rgb_wrist"]
        del f["Trial1/data/qp_arm"]
        f["Trial1/data/qp_arm"] = np.zeros((9, 7), np.float32)
    report = validate_path(path)
    assert not report.ok
    assert any("bad.h5:Trial0: missing keys: data/qv_ee, data/rgb_wrist" in e for e in report.errors)
    assert any("bad.h5:Trial1: data/qp_arm has shape (9, 7), expected (10, 7)" in e for e in report.errors)


def test_nan_inside_a_trial_is_an_error(tmp_path, trial_factory):
    t = trial_factory(0)
    t.qp_arm[4, 2] = np.nan
    report = validate_path(write_trials(tmp_path / "nan.h5", [t]))
    assert not report.ok
    assert "nan.h5:Trial0" in report.errors[0] and "[4]" in report.errors[0]


def test_not_hdf5_and_empty_folder(tmp_path):
    (tmp_path / "junk.h5").write_text("not hdf5")
    report = validate_path(tmp_path)
    assert not report.ok and "junk.h5" in report.errors[0]
    empty = tmp_path / "empty"
    empty.mkdir()
    assert not validate_path(empty).ok


def test_validate_data_command_exit_codes(synthetic_root, capsys):
    assert _run_cli(["validate-data", str(synthetic_root)]) == 0
    out = capsys.readouterr().out
    assert "files: 2" in out and "pick_butter: 1 trials" in out
    path = next(synthetic_root.rglob("*.h5"))
    path.write_bytes(path.read_bytes()[:1000])
    assert _run_cli(["validate-data", str(synthetic_root)]) == 1
    assert path.name in capsys.readouterr().out
