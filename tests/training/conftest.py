"""Tiny policies and synthetic datasets for trainer / checkpoint tests (CPU, one thread)."""

import pytest
import torch

from roboagent_study.policies import make_policy
from roboagent_study.training.synthetic import SyntheticChunkDataset
from roboagent_study.training.trainer import TrainerConfig

torch.set_num_threads(1)

TINY = dict(
    backbone_widths=[8, 8, 16, 16], backbone_blocks=[1, 1, 1, 1], dim_model=32, n_heads=2,
    dim_feedforward=64, n_encoder_layers=1, n_decoder_layers=2, n_vae_encoder_layers=1,
    chunk_size=5, image_hw=[32, 56],
)


@pytest.fixture
def tiny_params():
    return dict(TINY)


@pytest.fixture
def datasets():
    train = SyntheticChunkDataset(n_samples=10, chunk_size=5, seed=0)
    val = SyntheticChunkDataset(n_samples=4, chunk_size=5, seed=1)
    return train, val


@pytest.fixture
def make_tiny_policy(tiny_params, datasets):
    def make(seed=0, **overrides):
        torch.manual_seed(seed)
        return make_policy("mt_act", {**tiny_params, **overrides}, datasets[0].norm_stats)

    return make


@pytest.fixture
def tiny_trainer_config():
    def make(**overrides):
        params = dict(epochs=2, batch_size=4, lr=1e-3, log_every_steps=1, progress=False,
                      lr_schedule="cosine", warmup_steps=1, device="cpu")
        params.update(overrides)
        return TrainerConfig(**params)

    return make
