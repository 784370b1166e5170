"""Two-process data-parallel training under torchrun (gloo, CPU) at a tiny scale."""

import json
import os
import socket
import subprocess
import sys

import pytest
import torch

from roboagent_study.training.checkpoint import load_checkpoint


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_torchrun_two_processes(tiny_params, tmp_path):
    config = {
        "policy": {"name": "mt_act", "params": tiny_params},
        "trainer": {"epochs": 2, "batch_size": 4, "lr": 1e-3, "log_every_steps": 1, "progress": False,
                    "device": "cpu", "num_threads": 1},
        "data": {"kind": "synthetic", "val_fraction": 0.25, "n_samples": 12},
    }
    (tmp_path / "cfg.json").write_text(json.dumps(config))
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cmd = [sys.executable, "-m", "torch.distributed.run", "--nnodes", "1", "--nproc_per_node", "2",
           "--master_addr", "127.0.0.1", "--master_port", str(_free_port()),
           "-m", "roboagent_study.training.train", "--config", str(tmp_path / "cfg.json"),
           "--run-dir", str(tmp_path / "run")]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    ckpt = load_checkpoint(tmp_path / "run" / "last.pt")
    state = ckpt["trainer_state"]
    # 9 training samples, 2 ranks x 2 per rank: ceil(ceil(9 / 2) / 2) = 3 steps per epoch
    assert state["world_size"] == 2 and state["global_step"] == 6 and len(state["rng"]) == 2
    assert all(torch.isfinite(v).all() for v in ckpt["state_dict"].values() if v.is_floating_point())
    assert (tmp_path / "run" / "best.pt").exists() and (tmp_path / "run" / "metrics.csv").exists()
