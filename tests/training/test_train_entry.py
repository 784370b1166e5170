"""The training entry points: the module's main, the CLI sub-command, early config errors."""

import argparse
import json

import pytest

from roboagent_study.training import commands
from roboagent_study.training.train import main, run_training


def _config(tiny_params, **trainer):
    return {
        "policy": {"name": "mt_act", "params": tiny_params},
        "trainer": {"max_steps": 2, "batch_size": 4, "progress": False, "device": "cpu", **trainer},
        "data": {"kind": "synthetic", "val_fraction": 0.25, "n_samples": 8},
    }


def test_train_main_runs_and_resumes(tiny_params, tmp_path, capsys):
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text(json.dumps(_config(tiny_params)))  # JSON is valid YAML
    assert main(["--config", str(cfg), "--run-dir", str(tmp_path / "run")]) == 0
    assert "trained 2 steps (max_steps)" in capsys.readouterr().out
    cfg.write_text(json.dumps(_config(tiny_params, max_steps=3)))
    assert main(["--config", str(cfg), "--run-dir", str(tmp_path / "run"), "--resume"]) == 0
    assert "trained 3 steps" in capsys.readouterr().out
    assert main(["--config", str(cfg), "--run-dir", str(tmp_path / "run")]) == 2  # refuses to overwrite
    assert "already holds a run" in capsys.readouterr().err


def test_cli_sub_command_is_registered(tiny_params, tmp_path):
    parser = argparse.ArgumentParser()
    commands.add_commands(parser.add_subparsers(dest="command"))
    cfg = tmp_path / "cfg.json"
    cfg.write_text(json.dumps(_config(tiny_params)))
    args = parser.parse_args(["train", "--config", str(cfg), "--run-dir", str(tmp_path / "run")])
    assert args.handler(args) == 0
    assert (tmp_path / "run" / "last.pt").exists()


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda c: c["policy"]["params"].update(chunk_size=0), "chunk_size must be an integer >= 1, got 0"),
        (lambda c: c["policy"]["params"].update(widht=3), r"unknown MTACTConfig option\(s\) \['widht'\]"),
        (lambda c: c["trainer"].update(epoch=3), r"unknown TrainerConfig option\(s\) \['epoch'\]"),
        (lambda c: c.update(optimiser={}), r"unknown config section\(s\) \['optimiser'\]"),
        (lambda c: c["data"].update(kind="hdf5"), "data kind must be one of"),
        (lambda c: c["data"].update(kind="roboset"), "needs a data directory"),
    ],
)
def test_bad_config_fails_before_training(change, message, tiny_params, tmp_path):
    config = _config(tiny_params)
    change(config)
    with pytest.raises(ValueError, match=message):
        run_training(config, None, tmp_path / "run")
    assert not (tmp_path / "run").exists()
