import numpy as np
import pytest
import torch
from policy_testing import (
    IDENTITY_STATS,
    TINY_PER_STEP,
    assert_checkpoint_round_trip,
    fit,
    make_batch,
    make_obs,
)
from torch import nn

from roboagent_study.policies import make_config, make_policy
from roboagent_study.policies.blocks import SpatialSoftmax
from roboagent_study.policies.cacti import CACTIConfig, CACTIPolicy
from roboagent_study.policies.per_step import PerStepPolicy


def _tiny(**overrides):
    return {**TINY_PER_STEP, "camera_embed_dim": 16, **overrides}


@pytest.mark.parametrize("options", [{}, {"pooling": "spatial_softmax"}, {"camera_embed_dim": None}, {"loss": "l1"}],
                         ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()) or "default")
def test_shapes_and_gradients(options, norm_stats):
    torch.manual_seed(0)
    policy = make_policy("cacti", _tiny(**options), norm_stats)
    assert isinstance(policy, CACTIPolicy) and isinstance(policy, PerStepPolicy)
    batch = make_batch(batch_size=3, chunk=1, n_pad=0)
    loss, logs = policy.loss(batch)
    assert loss.shape == () and torch.isfinite(loss) and set(logs) == {"l1", "mse"}
    assert float(loss.detach()) == pytest.approx(logs[policy.config.loss])
    loss.backward()
    missing = [n for n, p in policy.named_parameters() if p.grad is None]
    assert not missing, missing
    policy.reset()
    action = policy.act(make_obs())
    assert action.shape == (8,) and action.dtype == np.float32 and np.all(np.isfinite(action))
    stacked = {k: np.stack([v, v, v]) for k, v in make_obs().items()}
    assert policy.act_batch(stacked).shape == (3, 8)


def test_it_differs_from_vil_as_documented():
    c = CACTIConfig()
    assert (c.film, c.pooling, c.camera_embed_dim, c.loss, c.chunk_size) == (False, "avg", 64, "mse", 1)
    cacti = make_policy("cacti", _tiny(), IDENTITY_STATS)
    vil = make_policy("vil", TINY_PER_STEP, IDENTITY_STATS)
    assert not any(b.film is not None for s in cacti.model.backbone.stages for b in s)
    assert any(b.film is not None for s in vil.model.backbone.stages for b in s)
    assert isinstance(cacti.model.pool, nn.Sequential) and isinstance(vil.model.pool, SpatialSoftmax)
    assert isinstance(cacti.model.camera_embed[1], nn.LayerNorm)


def test_language_reaches_the_actions_but_not_the_visual_representation():
    torch.manual_seed(0)
    policy = make_policy("cacti", _tiny(), IDENTITY_STATS).eval()
    b = make_batch(batch_size=2, chunk=1, n_pad=0)
    lang_b = torch.roll(b["lang"], 1, dims=1)
    with torch.no_grad():
        feat_a = policy.model.camera_features(b["images"], policy.model.lang_proj(b["lang"]))
        feat_b = policy.model.camera_features(b["images"], policy.model.lang_proj(lang_b))
    assert torch.equal(feat_a, feat_b)  # task-agnostic per-camera embeddings
    act_a = policy.predict_action(b["images"], b["qpos"], b["lang"])
    act_b = policy.predict_action(b["images"], b["qpos"], lang_b)
    assert (act_a - act_b).abs().max() > 1e-4


def test_overfits_a_tiny_batch():
    torch.manual_seed(0)
    policy = make_policy("cacti", _tiny(), IDENTITY_STATS)
    first, last, _, _ = fit(policy, make_batch(batch_size=4, chunk=1, n_pad=0), steps=150)
    assert last < first / 10


def test_save_load_gives_bit_identical_actions(norm_stats, tmp_path):
    torch.manual_seed(0)
    assert_checkpoint_round_trip(make_policy("cacti", _tiny(), norm_stats), tmp_path / "cacti.pt", "cacti")


@pytest.mark.parametrize(
    "bad, message",
    [
        ({"film": True}, "film must be False, got True.*vil"),
        ({"chunk_size": 2}, "chunk_size must be 1 .a per-step policy.*got 2"),
        ({"pooling": "attention"}, "pooling must be one of"),
        ({"loss": "nll"}, r"loss must be one of \('l1', 'mse'\), got 'nll'"),
        ({"lang_embed_dim": 0}, "lang_embed_dim must be an integer >= 1, got 0"),
        ({"backbone_widths": [8, 0, 16, 16]}, "must be positive integers"),
    ],
)
def test_bad_config_values_are_refused(bad, message):
    with pytest.raises(ValueError, match=message):
        make_config("cacti", _tiny(**bad))


def test_unknown_options_are_refused(norm_stats):
    with pytest.raises(ValueError, match="unknown CACTIConfig option"):
        make_policy("cacti", {"use_vae": True}, norm_stats)
