"""``train --continue``, what the DVC stages run: a killed run continues from its last.pt, a finished one
is not trained again, a run folder of another config, code or data starts over (with a message)."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
import yaml

from roboagent_study.training import fingerprint
from roboagent_study.training.checkpoint import load_checkpoint
from roboagent_study.training.train import main, prepare_run_dir, run_identity, run_training

REPO = Path(__file__).resolve().parents[2]


def _config(tiny_params, **trainer):
    return {"policy": {"name": "mt_act", "params": tiny_params},
            "trainer": {"max_steps": 12, "batch_size": 2, "device": "cpu", "num_threads": 1, "progress_every_s": 0.5,
                        "checkpoint_every_steps": 2, "lr_schedule": "constant", **trainer},
            "data": {"kind": "synthetic", "val_fraction": 0.25, "n_samples": 8}}


def test_a_killed_train_command_continues_to_the_straight_runs_weights(tiny_params, tmp_path):
    cfg = tmp_path / "cfg.json"
    cfg.write_text(json.dumps(_config(tiny_params, max_steps=60)))
    run = tmp_path / "runs" / "tiny"
    env = {**os.environ, "PYTHONPATH": str(REPO / "src"), "PYTHONDONTWRITEBYTECODE": "1"}
    cmd = [sys.executable, "-m", "roboagent_study.cli", "train", "--config", str(cfg), "--run-dir", str(run),
           "--continue"]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and proc.poll() is None:  # killed once a checkpoint mid-run is there
        last = run / "last.pt"
        if last.is_file():
            try:
                if 2 <= load_checkpoint(last)["trainer_state"]["global_step"] < 50:
                    break
            except Exception:  # noqa: BLE001 -- read while being replaced: look again
                pass
        time.sleep(0.05)
    if proc.poll() is not None:
        pytest.skip("the run finished before it could be killed (a very fast machine)")
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    killed_at = load_checkpoint(run / "last.pt")["trainer_state"]["global_step"]
    again = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr[-3000:]
    assert "continuing the run there (same config, code and data)" in again.stderr
    # the progress lines of the continued run start where the kill left it
    lines = [x for x in again.stderr.splitlines() if x.startswith("train tiny (mt_act): ")]
    assert lines and lines[0].startswith(f"train tiny (mt_act): {2 * (killed_at + 1)}/120 samples")
    assert lines[-1].startswith("train tiny (mt_act): 120/120 samples (100%)") and lines[-1].endswith("done")
    straight = run_training(_config(tiny_params, max_steps=60), None, tmp_path / "straight")
    a = load_checkpoint(straight.last_checkpoint)["state_dict"]
    b = load_checkpoint(run / "last.pt")["state_dict"]
    assert all(torch.equal(a[k], b[k]) for k in a), "the continued run ends at other weights"


def test_a_finished_run_is_kept_and_another_config_starts_over(tiny_params, tmp_path, capsys):
    cfg = tmp_path / "cfg.json"
    cfg.write_text(json.dumps(_config(tiny_params, max_steps=2, progress=False)))
    run = tmp_path / "run"
    argv = ["--config", str(cfg), "--run-dir", str(run), "--continue"]
    assert main(argv) == 0
    before = (run / "last.pt").stat().st_mtime_ns
    assert main(argv) == 0
    assert "finished earlier with this config, code and data; not trained again" in capsys.readouterr().err
    assert (run / "last.pt").stat().st_mtime_ns == before
    cfg.write_text(json.dumps(_config(tiny_params, max_steps=2, progress=False, lr=0.5)))
    (run / "snapshot_1min.pt").write_bytes(b"stale")  # anything of the earlier run goes
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "holds a run of another setting (it differs in config.trainer.lr); deleting it and starting over" in err
    assert not (run / "snapshot_1min.pt").exists()
    assert json.loads((run / "run_config.json").read_text())["config"]["trainer"]["lr"] == 0.5
    # an operational option (threads, progress lines) is not another setting
    cfg.write_text(json.dumps(_config(tiny_params, max_steps=2, progress=True, lr=0.5, num_threads=2)))
    assert main(argv) == 0
    assert "not trained again" in capsys.readouterr().err


def test_the_identity_follows_the_data_files_and_the_starting_checkpoint(tiny_params, tmp_path, capsys):
    data = tmp_path / "data"
    (data / "task").mkdir(parents=True)
    (data / "task" / "a.h5").write_bytes(b"x" * 10)
    config = {**_config(tiny_params), "data": {"kind": "roboset", "dirs": [str(data)]}}
    first = run_identity(config)
    assert run_identity(config) == first
    (data / "task" / "a.h5").write_bytes(b"y" * 11)  # a regenerated file
    changed = run_identity(config)
    assert changed["data"] != first["data"] and changed["config"] == first["config"]
    run = tmp_path / "run"
    run.mkdir()
    (run / "last.pt").write_bytes(b"")
    (run / "run_config.json").write_text(json.dumps({"identity": first}))
    (run / "seed1").mkdir()   # a further seed's run stays
    assert prepare_run_dir(run, changed) is False
    assert "it differs in data" in capsys.readouterr().err
    assert sorted(p.name for p in run.iterdir()) == ["seed1"]
    base = run_training(_config(tiny_params, max_steps=1, progress=False), None, tmp_path / "base")
    tuned = {**_config(tiny_params), "policy": {"name": "mt_act", "params": tiny_params,
                                                "init_from": str(tmp_path / "base")}}
    assert run_identity(tuned)["init_from"] == fingerprint.file_sha256(base.best_checkpoint)


def test_the_code_fingerprints_cover_what_the_stages_depend_on():
    """The source a train / eval stage lists in dvc.yaml is what its identity hashes."""
    stages = yaml.safe_load((REPO / "dvc.yaml").read_text())["stages"]
    prefix = "src/roboagent_study/"
    for stage, parts in (("train", fingerprint.TRAIN_CODE), ("train_plasticity", fingerprint.TRAIN_CODE),
                         ("finetune", fingerprint.TRAIN_CODE), ("eval", fingerprint.EVAL_CODE)):
        deps = {d[len(prefix):] for d in stages[stage]["do"]["deps"] if d.startswith(prefix)}
        assert deps == set(parts), stage
    code = fingerprint.code_fingerprint(["training"])
    assert code != fingerprint.code_fingerprint(["training", "policies"])
    with pytest.raises(FileNotFoundError, match="no nothing.py"):
        fingerprint.code_fingerprint(["nothing.py"])
