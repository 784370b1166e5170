"""Shared helpers of the policy tests: a tiny MT-ACT config, synthetic batches and observations."""

import numpy as np
import torch

from roboagent_study.constants import POLICY_CAMERA_ORDER, RGB_KEYS

#: The smallest MT-ACT worth testing: every component present, ~75k parameters.
TINY = dict(
    backbone_widths=[8, 8, 16, 16], backbone_blocks=[1, 1, 1, 1], dim_model=32, n_heads=2,
    dim_feedforward=64, n_encoder_layers=1, n_decoder_layers=2, n_vae_encoder_layers=1,
    chunk_size=5, image_hw=[32, 56],
)
IDENTITY_STATS = {"action_mean": [0.0] * 8, "action_std": [1.0] * 8, "qpos_mean": [0.0] * 7, "qpos_std": [1.0] * 7}


def make_batch(batch_size=3, chunk=5, hw=(32, 56), seed=0, n_pad=2):
    """A batch in the data contract of ``policies.base``; sample 0 ends ``n_pad`` steps early."""
    g = torch.Generator().manual_seed(seed)
    lang = torch.randn(batch_size, 384, generator=g)
    pad = torch.zeros(batch_size, chunk, dtype=torch.bool)
    if n_pad:
        pad[0, chunk - n_pad:] = True
    actions = torch.randn(batch_size, chunk, 8, generator=g)
    actions[pad] = 0.0
    return {
        "images": torch.randint(0, 256, (batch_size, 4, 3, *hw), generator=g, dtype=torch.uint8),
        "qpos": torch.randn(batch_size, 7, generator=g),
        "actions": actions,
        "action_pad": pad,
        "lang": lang / lang.norm(dim=1, keepdim=True),
        "task_index": torch.arange(batch_size) % 2,
    }


def make_obs(hw=(32, 56), seed=0, lang=None):
    """An env observation dict as the evaluator hands it to ``act``."""
    rng = np.random.default_rng(seed)
    obs = {RGB_KEYS[c]: rng.integers(0, 256, (*hw, 3), dtype=np.uint8) for c in POLICY_CAMERA_ORDER}
    obs["qp_arm"] = rng.normal(size=7)
    obs["qp_ee"] = rng.uniform(size=1)
    if lang is None:
        lang = rng.normal(size=384)
        lang = lang / np.linalg.norm(lang)
    obs["lang"] = np.asarray(lang, dtype=np.float32)
    return obs
