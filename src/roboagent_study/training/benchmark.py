"""Measure training throughput and act() latency of a policy config on this machine.

``python -m roboagent_study.training.benchmark --preset cpu --batch-size 8 --threads 2``

Training throughput is forward + backward + AdamW step on random batches (samples/s, data
loading excluded); act latency is one ``act()`` call on a single observation with temporal
aggregation (one chunk prediction per call), median over the timed calls.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import torch

from roboagent_study.constants import POLICY_CAMERA_ORDER, RGB_KEYS
from roboagent_study.policies import make_policy
from roboagent_study.policies.base import config_to_dict
from roboagent_study.policies.mt_act import MTACTConfig

PRESETS = {"cpu": MTACTConfig.cpu_scale, "paper": MTACTConfig.paper_scale}
IDENTITY_STATS = {"action_mean": [0.0] * 8, "action_std": [1.0] * 8, "qpos_mean": [0.0] * 7, "qpos_std": [1.0] * 7}


def _batch(cfg: MTACTConfig, batch_size: int, hw: tuple[int, int]) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(0)
    return {
        "images": torch.randint(0, 256, (batch_size, cfg.n_cameras, 3, *hw), generator=g, dtype=torch.uint8),
        "qpos": torch.randn(batch_size, cfg.qpos_dim, generator=g),
        "actions": torch.randn(batch_size, cfg.chunk_size, cfg.action_dim, generator=g),
        "action_pad": torch.zeros(batch_size, cfg.chunk_size, dtype=torch.bool),
        "lang": torch.nn.functional.normalize(torch.randn(batch_size, cfg.lang_dim, generator=g), dim=1),
        "task_index": torch.zeros(batch_size, dtype=torch.int64),
    }


def benchmark(
    params: Mapping[str, Any], batch_size: int = 8, train_iters: int = 10, act_iters: int = 20,
    warmup: int = 2, device: str = "cpu",
) -> dict[str, Any]:
    torch.manual_seed(0)
    policy = make_policy("mt_act", params, IDENTITY_STATS).to(device)
    cfg = policy.config
    hw = cfg.image_hw or (72, 128)
    batch = {k: v.to(device) for k, v in _batch(cfg, batch_size, hw).items()}
    opt = torch.optim.AdamW(policy.parameters(), lr=1e-5)
    policy.train()
    sync = torch.cuda.synchronize if device.startswith("cuda") else (lambda: None)
    for i in range(warmup + train_iters):
        if i == warmup:
            sync()
            t0 = time.perf_counter()
        loss, _ = policy.loss(batch)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
    sync()
    train_s = time.perf_counter() - t0

    rng = np.random.default_rng(0)
    obs = {RGB_KEYS[c]: rng.integers(0, 256, (*hw, 3), dtype=np.uint8) for c in POLICY_CAMERA_ORDER}
    obs.update(qp_arm=rng.normal(size=7), qp_ee=np.ones(1), lang=rng.normal(size=384).astype(np.float32))
    policy.reset()
    times = []
    for i in range(warmup + act_iters):
        t = time.perf_counter()
        policy.act(obs)
        if i >= warmup:
            times.append(time.perf_counter() - t)
    return {
        "config": config_to_dict(cfg),
        "n_parameters": sum(p.numel() for p in policy.parameters()),
        "image_hw": list(hw),
        "batch_size": batch_size,
        "threads": torch.get_num_threads(),
        "device": device,
        "train_samples_per_s": batch_size * train_iters / train_s,
        "train_step_ms": 1000 * train_s / train_iters,
        "act_ms_median": 1000 * statistics.median(times),
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m roboagent_study.training.benchmark", description=__doc__)
    parser.add_argument("--preset", choices=sorted(PRESETS), default="cpu")
    parser.add_argument("--params", default="{}", help="JSON overrides of the preset's MT-ACT options")
    parser.add_argument("--batch-size", type=int, default=8)
    parser.add_argument("--train-iters", type=int, default=10)
    parser.add_argument("--act-iters", type=int, default=20)
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--device", default="cpu")
    args = parser.parse_args(argv)
    if args.threads:
        torch.set_num_threads(args.threads)
    params = config_to_dict(PRESETS[args.preset](**json.loads(args.params)))
    print(json.dumps(benchmark(params, args.batch_size, args.train_iters, args.act_iters, device=args.device), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
