import dataclasses

import pytest

from roboagent_study.policies.base import config_from_dict, config_to_dict
from roboagent_study.policies.mt_act import MTACTConfig


def test_defaults_are_the_paper_hyperparameters():
    c = MTACTConfig()
    # paper_numbers.yaml, table "Hyper-parameters for MT-ACT", and the release's facts
    assert (c.chunk_size, c.dim_feedforward, c.n_heads, c.dropout) == (20, 3200, 8, 0.1)
    assert (c.n_encoder_layers, c.n_decoder_layers, c.dim_model) == (4, 7, 512)
    assert (c.lang_dim, c.latent_dim, c.kl_weight, c.temporal_agg_k) == (384, 32, 10.0, 0.01)
    assert c.backbone_widths == (64, 128, 256, 512) and c.backbone_blocks == (2, 2, 2, 2)  # ResNet-18
    assert c.film and c.film_stages == (2, 3, 4) and not c.first_layer_only_bug


def test_dict_round_trip_is_lossless():
    c = MTACTConfig.cpu_scale(film=False)
    d = config_to_dict(c)
    assert isinstance(d["backbone_widths"], list) and isinstance(d["image_hw"], list)
    assert config_from_dict(MTACTConfig, d) == c


def test_unknown_option_lists_valid_ones():
    with pytest.raises(ValueError, match=r"unknown MTACTConfig option\(s\) \['chunksize'\].*chunk_size"):
        config_from_dict(MTACTConfig, {"chunksize": 10})


@pytest.mark.parametrize(
    "params, message",
    [
        ({"chunk_size": 0}, "chunk_size must be an integer >= 1, got 0"),
        ({"chunk_size": 2.5}, "chunk_size must be an integer >= 1, got 2.5"),
        ({"dim_model": 100, "n_heads": 8}, "dim_model=100 must be divisible by n_heads=8"),
        ({"dim_model": 6, "n_heads": 1}, "dim_model=6 must be a multiple of 4"),
        ({"use_language": False}, "film=True needs use_language=True"),
        ({"execution": "ensemble"}, "execution must be one of"),
        ({"temporal_agg_k": -0.1}, "temporal_agg_k must be >= 0, got -0.1"),
        ({"kl_weight": -1.0}, "kl_weight must be >= 0"),
        ({"dropout": 1.0}, r"dropout must be in \[0, 1\), got 1.0"),
        ({"backbone_widths": (8, 16)}, "must be non-empty and of equal length"),
        ({"film_stages": (5,)}, r"film_stages \(5,\) must lie in 1..4"),
        ({"image_hw": (32,)}, "image_hw must be"),
        ({"film": "yes"}, "film must be true or false, got 'yes'"),
    ],
)
def test_bad_values_raise_with_the_value(params, message):
    with pytest.raises(ValueError, match=message):
        MTACTConfig(**params)


def test_cpu_scale_is_small_and_keeps_the_method():
    c, p = MTACTConfig.cpu_scale(), MTACTConfig()
    assert c.dim_model < p.dim_model and c.backbone_widths[0] < p.backbone_widths[0]
    same = ("chunk_size", "latent_dim", "kl_weight", "film", "film_stages", "execution", "temporal_agg_k")
    assert all(getattr(c, f) == getattr(p, f) for f in same)
    assert dataclasses.replace(c, chunk_size=40).chunk_size == 40
