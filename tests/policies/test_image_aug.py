"""Random shifts of the camera views: integer translations with the border repeated, training only."""

import pytest
import torch

from roboagent_study.policies.image_aug import random_shift


def test_each_view_is_an_integer_translation_with_replicated_border():
    torch.manual_seed(0)
    x = torch.randint(0, 256, (3, 4, 3, 9, 11), dtype=torch.uint8)
    y = random_shift(x, 2)
    assert y.shape == x.shape and y.dtype == torch.uint8
    flat_x, flat_y = x.reshape(-1, 3, 9, 11), y.reshape(-1, 3, 9, 11)
    shifted = 0
    for a, b in zip(flat_x, flat_y):
        # exactly one offset in [-2, 2]^2 explains the output
        pad = torch.nn.functional.pad(a[None].float(), (2, 2, 2, 2), mode="replicate")[0]
        hits = [(dy, dx) for dy in range(5) for dx in range(5)
                if torch.equal(pad[:, dy:dy + 9, dx:dx + 11], b.float())]
        assert hits, "the output is not a replicate-padded crop of the input"
        shifted += hits[0] != (2, 2)
    assert shifted > 0  # not every view left in place


def test_zero_pad_is_identity_and_negative_is_refused():
    x = torch.zeros(2, 3, 4, 4)
    assert random_shift(x, 0) is x
    with pytest.raises(ValueError, match="-1"):
        random_shift(x, -1)


def test_mt_act_shifts_training_batches_only(monkeypatch):
    import roboagent_study.policies.mt_act.modeling as modeling
    from roboagent_study.policies import make_policy
    from roboagent_study.policies.mt_act import MTACTConfig
    stats = {"action_mean": [0.0] * 8, "action_std": [1.0] * 8, "qpos_mean": [0.0] * 7, "qpos_std": [1.0] * 7}
    cfg = dict(image_hw=(16, 24), backbone_widths=(4, 4, 8, 8), dim_model=16, dim_feedforward=16, n_heads=2,
               n_encoder_layers=1, n_decoder_layers=1, n_vae_encoder_layers=1, chunk_size=4, random_shift=3)
    policy = make_policy("mt_act", cfg, stats)
    g = torch.Generator().manual_seed(0)
    batch = {"images": torch.randint(0, 256, (2, 4, 3, 16, 24), generator=g, dtype=torch.uint8),
             "qpos": torch.randn(2, 7, generator=g), "actions": torch.randn(2, 4, 8, generator=g),
             "action_pad": torch.zeros(2, 4, dtype=torch.bool),
             "lang": torch.nn.functional.normalize(torch.randn(2, 384, generator=g), dim=1),
             "task_index": torch.zeros(2, dtype=torch.int64)}
    policy.eval()  # validation: no shift, so the loss is the same twice (CVAE noise reseeded)
    losses = []
    for _ in range(2):
        torch.manual_seed(1)
        losses.append(float(policy.loss(batch)[0].detach()))
    assert losses[0] == losses[1]
    calls = []
    monkeypatch.setattr(modeling, "random_shift", lambda images, pad: calls.append(pad) or images)
    policy.loss(batch)
    assert calls == []  # eval mode: never shifted
    policy.train()
    policy.loss(batch)
    assert calls == [3]
    with pytest.raises(ValueError, match="random_shift"):
        make_policy("mt_act", {**cfg, "random_shift": -2}, stats)
