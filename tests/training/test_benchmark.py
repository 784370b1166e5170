"""The training benchmark times the fp32 batch-8 baseline and the recipe in one run."""

import pytest

from roboagent_study.training.benchmark import benchmark


def test_benchmark_reports_baseline_recipe_ratio_and_peak_share(tiny_params):
    params = {**tiny_params, "image_hw": [32, 56]}
    trainer = {"precision": "bf16", "channels_last": True, "batch_size": 4}
    out = benchmark(params, trainer, rounds=1, steps=1, warmup=1)
    assert out["baseline"] == {"precision": "fp32", "channels_last": False, "batch_size": 8}
    assert out["recipe"]["precision_resolved"] == "bf16" and out["recipe"]["batch_size"] == 4
    assert out["ratio"] == pytest.approx(out["samples_per_s"] / out["baseline_samples_per_s"])
    assert out["flops_per_sample"] > 1e6
    if out["recipe_peak_flops"] is not None:  # /proc/cpuinfo read
        assert 0 < out["recipe_peak_fraction"] < 1
        assert out["recipe_peak_flops"] == pytest.approx(2 * out["baseline_peak_flops"])
