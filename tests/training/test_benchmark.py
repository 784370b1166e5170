"""The training benchmark times the fp32 batch-8 baseline and the recipe in one run, each in a process
of its own by default, and records the machine."""

import pytest

from roboagent_study.training.benchmark import benchmark


@pytest.mark.parametrize("isolate", [True, False])
def test_benchmark_reports_baseline_recipe_ratio_and_peak_share(tiny_params, isolate):
    params = {**tiny_params, "image_hw": [32, 56]}
    trainer = {"precision": "bf16", "channels_last": True, "batch_size": 4}
    out = benchmark(params, trainer, rounds=1, steps=1, warmup=1, isolate=isolate)
    assert out["isolated"] is isolate and out["baseline_precision"] == "fp32"
    assert out["machine"]["cpu_model"] and "cpu_flags" in out["machine"]
    assert out["baseline"] == {"precision": "fp32", "channels_last": False, "batch_size": 8, "stock_modules": True}
    assert out["recipe"]["precision_resolved"] == "bf16" and out["recipe"]["batch_size"] == 4
    assert out["ratio"] == pytest.approx(out["samples_per_s"] / out["baseline_samples_per_s"])
    assert out["flops_per_sample"] > 1e6
    if out["recipe_peak_flops"] is not None:  # /proc/cpuinfo read
        assert 0 < out["recipe_peak_fraction"] < 1
        assert out["recipe_peak_flops"] == pytest.approx(2 * out["baseline_peak_flops"])


def test_stock_modules_compute_what_the_policy_computes(tiny_params):
    import torch

    from roboagent_study.policies import make_policy
    from roboagent_study.policies.attention import Dropout, MultiheadAttention
    from roboagent_study.training.benchmark import IDENTITY_STATS, use_stock_modules

    params = {**tiny_params, "image_hw": [32, 56]}
    torch.manual_seed(0)
    ours = make_policy("mt_act", params, IDENTITY_STATS).eval()
    torch.manual_seed(0)
    stock = use_stock_modules(make_policy("mt_act", params, IDENTITY_STATS)).eval()
    assert not any(isinstance(m, (Dropout, MultiheadAttention)) for m in stock.modules())
    assert any(isinstance(m, torch.nn.MultiheadAttention) for m in stock.modules())
    images = torch.randint(0, 256, (2, ours.config.n_cameras, 3, 32, 56), dtype=torch.uint8)
    qpos, lang = torch.randn(2, 7), torch.randn(2, ours.config.lang_dim)
    torch.testing.assert_close(stock.predict_chunk(images, qpos, lang), ours.predict_chunk(images, qpos, lang),
                               rtol=1e-4, atol=1e-5)
