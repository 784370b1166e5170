"""An evaluation's start-up stays light: no ``torch._dynamo`` (~2 s to import here), which only creating an
optimizer needs (``torch.optim``'s ``add_param_group``): eval stages never create one. (The sentence model,
``transformers``, imports it too: an instruction missing from the training's embedding cache loads it.)"""

import json
import os
import subprocess
import sys
from pathlib import Path

import torch
from conftest import fake_embeddings

from roboagent_study.policies import make_policy
from roboagent_study.sim.tasks import get_task
from roboagent_study.training.checkpoint import save_checkpoint

REPO = Path(__file__).resolve().parents[2]
TINY = dict(backbone_widths=[8, 8, 16, 16], backbone_blocks=[1, 1, 1, 1], dim_model=32, n_heads=2,
            dim_feedforward=64, n_encoder_layers=1, n_decoder_layers=2, n_vae_encoder_layers=1, chunk_size=5,
            image_hw=[32, 56])
STATS = {"action_mean": [0.0] * 8, "action_std": [1.0] * 8, "qpos_mean": [0.0] * 7, "qpos_std": [1.0] * 7}
PROBE = """
import sys
from roboagent_study.cli import main
rc = main(sys.argv[1:])
print("DYNAMO", "torch._dynamo" in sys.modules, "RC", rc)
"""


def test_an_evaluation_of_a_trained_policy_does_not_import_dynamo(tmp_path):
    torch.manual_seed(0)
    save_checkpoint(tmp_path / "run" / "best.pt", make_policy("mt_act", TINY, STATS))
    sentence = get_task("plunge_toaster").instruction
    cache = tmp_path / "instruction_embeddings.json"
    cache.write_text(json.dumps({"model": "sentence-transformers/all-MiniLM-L6-v2", "dim": 384,
                                 "embeddings": {sentence: fake_embeddings([sentence])[sentence].tolist()}}))
    env = {**os.environ, "PYTHONPATH": str(REPO / "src"), "PYTHONDONTWRITEBYTECODE": "1"}
    args = ["evaluate", "--checkpoint", str(tmp_path / "run"), "--level", "L1", "--tasks", "plunge_toaster",
            "--episodes", "1", "--horizon", "2", "--workers", "1", "--videos", "0", "--out", str(tmp_path / "ev"),
            "--params", str(tmp_path / "none.yaml"), "--embedding-cache", str(cache), "--quiet"]
    proc = subprocess.run([sys.executable, "-c", PROBE, *args], env=env, capture_output=True, text=True, timeout=300)
    assert "DYNAMO False RC 0" in proc.stdout, proc.stdout[-2000:] + proc.stderr[-2000:]
