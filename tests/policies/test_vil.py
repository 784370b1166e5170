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

from roboagent_study.policies import make_config, make_policy
from roboagent_study.policies.per_step import PerStepPolicy
from roboagent_study.policies.vil import VILConfig, VILPolicy

OPTIONS = [
    {},
    {"film": False},
    {"pooling": "avg"},
    {"camera_embed_dim": 12},
    {"loss": "mse"},
    {"dropout": 0.2},
    {"stem_maxpool": False},
    {"mlp_hidden": []},
]


def _tiny(**overrides):
    return {**TINY_PER_STEP, **overrides}


@pytest.mark.parametrize("options", OPTIONS, ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()) or "default")
def test_shapes_and_gradients_for_every_option(options, norm_stats):
    torch.manual_seed(0)
    policy = make_policy("vil", _tiny(**options), norm_stats)
    assert isinstance(policy, VILPolicy) and isinstance(policy, PerStepPolicy)
    batch = make_batch(batch_size=3, chunk=1, n_pad=0)
    loss, logs = policy.loss(batch)
    assert loss.shape == () and torch.isfinite(loss)
    assert set(logs) == set(policy.log_keys) == {"l1", "mse"}
    assert float(loss.detach()) == pytest.approx(logs[policy.config.loss])
    loss.backward()
    missing = [n for n, p in policy.named_parameters() if p.grad is None]
    assert not missing, missing  # every parameter takes part (DDP needs it)
    assert policy.predict_action(batch["images"], batch["qpos"], batch["lang"]).shape == (3, 8)
    policy.reset()
    action = policy.act(make_obs())
    assert action.shape == (8,) and action.dtype == np.float32 and np.all(np.isfinite(action))
    stacked = {k: np.stack([v, v]) for k, v in make_obs().items()}
    assert policy.act_batch(stacked).shape == (2, 8)


def test_defaults_are_the_documented_choices():
    c = VILConfig()
    assert c.chunk_size == 1 and c.film and c.film_stages == (2, 3, 4)
    assert c.pooling == "spatial_softmax" and c.loss == "l1" and c.camera_embed_dim is None
    assert make_config("vil", {"image_hw": [72, 128]}).image_hw == (72, 128)


def test_film_sits_in_stages_2_3_4_and_conditions_the_backbone():
    torch.manual_seed(0)
    policy = make_policy("vil", _tiny(), IDENTITY_STATS).eval()
    has_film = [[b.film is not None for b in stage] for stage in policy.model.backbone.stages]
    assert has_film == [[False], [True], [True], [True]]
    b = make_batch(batch_size=1, chunk=1, n_pad=0)
    with torch.no_grad():
        emb_a = policy.model.lang_proj(b["lang"])
        emb_b = policy.model.lang_proj(torch.roll(b["lang"], 1, dims=1))
        feat_a = policy.model.camera_features(b["images"], emb_a)
        feat_b = policy.model.camera_features(b["images"], emb_b)
    assert (feat_a - feat_b).abs().max() > 1e-4


@pytest.mark.parametrize("film", [True, False])
def test_two_instructions_give_different_actions(film):
    torch.manual_seed(0)
    policy = make_policy("vil", _tiny(film=film), IDENTITY_STATS)
    obs = make_obs(seed=3)
    lang_b = np.roll(obs["lang"], 1)
    a = policy.act(obs)
    b = policy.act({**obs, "lang": lang_b})
    assert np.abs(a - b).max() > 1e-4
    assert np.array_equal(a, policy.act(obs))  # deterministic: no state, eval mode


def test_overfits_a_tiny_batch():
    torch.manual_seed(0)
    policy = make_policy("vil", _tiny(), IDENTITY_STATS)
    first, last, first_logs, logs = fit(policy, make_batch(batch_size=4, chunk=1, n_pad=0), steps=150)
    assert last < first / 10 and logs["l1"] < first_logs["l1"] / 10


def test_a_padded_next_action_is_not_fitted():
    policy = make_policy("vil", _tiny(), IDENTITY_STATS)
    batch = make_batch(batch_size=3, chunk=1, n_pad=0)
    batch["action_pad"][0, 0] = True
    loss, _ = policy.loss(batch)
    batch["actions"][0] = 123.0
    loss2, _ = policy.loss(batch)
    assert torch.equal(loss, loss2)


def test_act_normalises_qpos_and_unnormalises_actions(norm_stats):
    policy = make_policy("vil", _tiny(), norm_stats)
    obs = make_obs()
    action = policy.act(obs)
    images = torch.stack([torch.from_numpy(obs[f"rgb_{c}"]).permute(2, 0, 1) for c in ("left", "top", "right", "wrist")])
    qpos = (torch.tensor(obs["qp_arm"], dtype=torch.float32) - torch.tensor(norm_stats["qpos_mean"])) / torch.tensor(
        norm_stats["qpos_std"]
    )
    pred = policy.predict_action(images[None], qpos[None], torch.from_numpy(obs["lang"])[None])[0]
    expected = pred * torch.tensor(norm_stats["action_std"]) + torch.tensor(norm_stats["action_mean"])
    np.testing.assert_allclose(action, expected.numpy(), rtol=1e-6, atol=1e-6)


def test_save_load_gives_bit_identical_actions(norm_stats, tmp_path):
    torch.manual_seed(0)
    assert_checkpoint_round_trip(make_policy("vil", _tiny(), norm_stats), tmp_path / "vil.pt", "vil")


@pytest.mark.parametrize(
    "bad, message",
    [
        ({"chunk_size": 20}, "chunk_size must be 1 .a per-step policy.*got 20"),
        ({"pooling": "max"}, r"pooling must be one of \('spatial_softmax', 'avg'\), got 'max'"),
        ({"loss": "huber"}, r"loss must be one of \('l1', 'mse'\), got 'huber'"),
        ({"n_keypoints": 0}, "n_keypoints must be an integer >= 1, got 0"),
        ({"film_stages": [5]}, r"film_stages \(5,\) must lie in 1..4"),
        ({"dropout": 1.0}, r"dropout must be in \[0, 1\), got 1.0"),
        ({"mlp_hidden": [64, 0]}, r"mlp_hidden must be positive integers, got \(64, 0\)"),
        ({"camera_embed_dim": 0}, "camera_embed_dim must be None or an integer >= 1, got 0"),
        ({"backbone_blocks": [1, 1]}, "must be non-empty and of equal length"),
        ({"image_hw": [32]}, r"image_hw must be \(height, width\)"),
        ({"film": "yes"}, "film must be true or false, got 'yes'"),
    ],
)
def test_bad_config_values_are_refused(bad, message):
    with pytest.raises(ValueError, match=message):
        make_config("vil", _tiny(**bad))


def test_wrong_inputs_are_refused():
    policy = make_policy("vil", _tiny(), IDENTITY_STATS)
    with pytest.raises(ValueError, match="image_hw"):
        policy.act(make_obs(hw=(48, 64)))
    with pytest.raises(ValueError, match="lacks"):
        policy.act({k: v for k, v in make_obs().items() if k != "lang"})
    with pytest.raises(ValueError, match=r"batch\['actions'\] has shape \(3, 5, 8\).*chunk_size=1"):
        policy.loss(make_batch(chunk=5))
    with pytest.raises(ValueError, match="lacks"):
        policy.loss({k: v for k, v in make_batch(chunk=1, n_pad=0).items() if k != "lang"})
