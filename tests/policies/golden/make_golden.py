"""Regenerate the MT-ACT golden outputs: ``python tests/policies/golden/make_golden.py``.

A seeded tiny MT-ACT on a seeded batch: loss terms, gradient norms per component and the
inference chunk. ``test_mt_act_golden.py`` recomputes these with ``compute_golden`` and compares
with the committed ``mt_act_golden.json``; regenerate only after a deliberate model change, and
say so in the commit.
"""

from __future__ import annotations

import json
from pathlib import Path

import torch

GOLDEN_PATH = Path(__file__).with_name("mt_act_golden.json")

CONFIG = dict(
    backbone_widths=[8, 8, 16, 16], backbone_blocks=[1, 1, 1, 1], dim_model=32, n_heads=2,
    dim_feedforward=64, n_encoder_layers=2, n_decoder_layers=2, n_vae_encoder_layers=1,
    chunk_size=5, image_hw=[32, 56], dropout=0.1,
)
NORM_STATS = {
    "action_mean": [0.05 * i for i in range(8)], "action_std": [0.5 + 0.05 * i for i in range(8)],
    "qpos_mean": [0.1 * i for i in range(7)], "qpos_std": [1.0 + 0.1 * i for i in range(7)],
}
COMPONENTS = ("lang_proj", "vae_", "latent_out_proj", "backbone", "image_proj", "qpos_proj",
              "extra_pos", "encoder", "decoder", "query_pos", "action_head")


def _batch() -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(1234)
    b, h = 4, CONFIG["chunk_size"]
    pad = torch.zeros(b, h, dtype=torch.bool)
    pad[1, 3:] = True
    actions = torch.randn(b, h, 8, generator=g)
    actions[pad] = 0.0
    lang = torch.randn(b, 384, generator=g)
    return {
        "images": torch.randint(0, 256, (b, 4, 3, 32, 56), generator=g, dtype=torch.uint8),
        "qpos": torch.randn(b, 7, generator=g),
        "actions": actions,
        "action_pad": pad,
        "lang": lang / lang.norm(dim=1, keepdim=True),
        "task_index": torch.arange(b),
    }


def compute_golden() -> dict:
    from roboagent_study.policies import make_policy

    torch.set_num_threads(1)
    torch.manual_seed(0)
    policy = make_policy("mt_act", CONFIG, NORM_STATS)
    batch = _batch()
    torch.manual_seed(1)  # dropout and the CVAE sample
    loss, logs = policy.loss(batch)
    loss.backward()
    grads = {}
    for comp in COMPONENTS:
        gs = [p.grad for n, p in policy.model.named_parameters() if n.startswith(comp)]
        grads[comp] = float(torch.sqrt(sum((g.double() ** 2).sum() for g in gs)))
    all_g = torch.cat([p.grad.flatten().double() for p in policy.parameters()])
    chunk = policy.predict_chunk(batch["images"], batch["qpos"], batch["lang"])
    return {
        "config": CONFIG,
        "torch_version": torch.__version__,
        "n_parameters": sum(p.numel() for p in policy.parameters()),
        "loss": float(loss.detach()),
        "l1": logs["l1"],
        "kld": logs["kld"],
        "grad_norm_total": float(all_g.norm()),
        "grad_abs_mean": float(all_g.abs().mean()),
        "grad_norm_by_component": grads,
        "inference_chunk_mean": float(chunk.double().mean()),
        "inference_chunk_std": float(chunk.double().std()),
        "inference_first_action": [float(v) for v in chunk[0, 0]],
    }


if __name__ == "__main__":
    GOLDEN_PATH.write_text(json.dumps(compute_golden(), indent=2) + "\n")
    print(f"wrote {GOLDEN_PATH}")
