"""Rollouts run the policy's forward in the trainer's precision option ("auto" by default: bf16
where the CPU has it, fp32 elsewhere; MT-ACT holds bf16 weights then); actions come back in fp32
either way."""

import numpy as np
import pytest
import torch

from roboagent_study.evaluation.policy_loader import policy_spec
from roboagent_study.policies import make_policy
from roboagent_study.policies import precision as precision_mod
from roboagent_study.training.checkpoint import save_checkpoint

TINY = dict(backbone_widths=[8, 8, 16, 16], backbone_blocks=[1, 1, 1, 1], dim_model=32, n_heads=2,
            dim_feedforward=64, n_encoder_layers=1, n_decoder_layers=2, n_vae_encoder_layers=1, chunk_size=5,
            image_hw=[32, 56])
STATS = {"action_mean": [0.0] * 8, "action_std": [1.0] * 8, "qpos_mean": [0.0] * 7, "qpos_std": [1.0] * 7}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    torch.manual_seed(0)
    d = tmp_path_factory.mktemp("mt_act_run")
    save_checkpoint(d / "best.pt", make_policy("mt_act", TINY, STATS))
    return d


def _obs(n=2):
    rng = np.random.default_rng(0)
    obs = {f"rgb_{c}": rng.integers(0, 256, (n, 32, 56, 3), dtype=np.uint8) for c in ("left", "right", "top", "wrist")}
    obs.update(qp_arm=rng.normal(size=(n, 7)).astype(np.float32), qp_ee=np.ones((n, 1), np.float32),
               lang=rng.normal(size=(n, 384)).astype(np.float32))
    return obs


def _actions(policy, steps=3):
    policy.reset()
    return np.stack([policy.act_batch(_obs()) for _ in range(steps)])  # chunk, then aggregation


def test_auto_falls_back_to_fp32_in_rollouts_where_bf16_is_unsupported(monkeypatch, run_dir):
    monkeypatch.setattr(precision_mod, "bf16_supported", lambda device="cpu": False)
    spec, _ = policy_spec("mt_act", run_dir)
    assert spec.precision == "auto"
    auto = spec.build()
    assert auto.inference_precision == "fp32"
    assert all(p.dtype == torch.float32 for p in auto.parameters())
    assert auto.model.backbone.stem[0].weight.is_contiguous(memory_format=torch.channels_last)


def test_bf16_rollouts_return_fp32_actions_close_to_fp32(run_dir):
    spec, _ = policy_spec("mt_act", run_dir)
    fp32 = _actions(type(spec)(**{**spec.__dict__, "precision": "fp32"}).build())
    policy = type(spec)(**{**spec.__dict__, "precision": "bf16"}).build()
    assert policy.inference_precision == "bf16"
    assert all(p.dtype == torch.bfloat16 for p in policy.model.parameters())  # cast once, no autocast
    assert policy.normalizer.qpos_mean.dtype == torch.float32
    assert policy.model.backbone.stem[0].weight.is_contiguous(memory_format=torch.channels_last)
    bf16 = _actions(policy)
    assert bf16.dtype == np.float32
    assert not np.array_equal(bf16, fp32)  # the forward did run in bf16
    np.testing.assert_allclose(bf16, fp32, atol=0.1)


def test_auto_means_bf16_weights_where_bf16_is_native(monkeypatch, run_dir):
    monkeypatch.setattr(precision_mod, "bf16_supported", lambda device="cpu": True)
    spec, _ = policy_spec("mt_act", run_dir)
    policy = spec.build()
    assert policy.inference_precision == "bf16"
    assert policy.model.action_head.weight.dtype == torch.bfloat16
    assert _actions(policy).dtype == np.float32


def test_set_inference_precision_rejects_an_unresolved_precision(run_dir):
    spec, _ = policy_spec("mt_act", run_dir)
    with pytest.raises(ValueError, match="'auto'"):
        spec.build().set_inference_precision("auto")
