"""Checkpoints load through one function; a trained-policy checkpoint runs in the harness."""

import pytest
import torch
from conftest import fake_embeddings

from roboagent_study.evaluation.policy_loader import load_policy, policy_spec, resolve_checkpoint
from roboagent_study.evaluation.runner import evaluate
from roboagent_study.policies import make_policy
from roboagent_study.sim.tasks import get_task
from roboagent_study.training.checkpoint import save_checkpoint

TINY = dict(backbone_widths=[8, 8, 16, 16], backbone_blocks=[1, 1, 1, 1], dim_model=32, n_heads=2,
            dim_feedforward=64, n_encoder_layers=1, n_decoder_layers=2, n_vae_encoder_layers=1, chunk_size=5,
            image_hw=[32, 56])
STATS = {"action_mean": [0.0] * 8, "action_std": [1.0] * 8, "qpos_mean": [0.0] * 7, "qpos_std": [1.0] * 7}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    torch.manual_seed(0)
    d = tmp_path_factory.mktemp("mt_act_run")
    policy = make_policy("mt_act", TINY, STATS)
    save_checkpoint(d / "last.pt", policy)
    save_checkpoint(d / "best.pt", policy)
    return d


def test_run_folder_resolves_to_best(run_dir):
    assert resolve_checkpoint(run_dir).name == "best.pt"
    assert resolve_checkpoint(run_dir / "last.pt").name == "last.pt"
    policy = load_policy(run_dir)
    assert policy.name == "mt_act" and not policy.training


def test_spec_checks_method_and_reads_image_size(run_dir):
    spec, info = policy_spec(None, run_dir)
    assert (spec.method, spec.run, info["image_hw"]) == ("mt_act", run_dir.name, (32, 56))
    with pytest.raises(ValueError, match="stand-in and takes no checkpoint"):
        policy_spec("expert", run_dir)


def test_mt_act_checkpoint_in_the_harness_serial_and_lockstep(run_dir, tmp_path, tiny_config):
    spec, _ = policy_spec("mt_act", run_dir)
    cfg = tiny_config(tasks=("plunge_toaster",), episodes=2, horizon=3, image_size=(32, 56))
    emb = fake_embeddings([get_task("plunge_toaster").instruction])
    one = evaluate(cfg, spec, tmp_path / "one", embeddings=emb)
    cfg.envs_per_worker = 2
    two = evaluate(cfg, spec, tmp_path / "two", embeddings=emb)
    for res in (one, two):
        assert not res.errors and [r["steps"] for r in res.rows] == [3, 3]
        assert all(r["method"] == "mt_act" and r["run"] == run_dir.name for r in res.rows)
        assert res.timing["policy_share"] > 0
    assert two.timing["envs_per_worker"] == 2
