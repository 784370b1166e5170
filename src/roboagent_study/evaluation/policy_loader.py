"""The one place the harness touches the training code: method names and checkpoint loading.

A *method* is a registered policy name (``policies.registry``; its weights come from a
checkpoint) or a stand-in (``stand_ins.STAND_INS``: ``expert``, ``hold``, ``random``; no checkpoint).
``--checkpoint`` is a checkpoint file or a run folder (``best.pt``, else ``last.pt``, as the
trainer writes them). Should the checkpoint format change, only this module changes.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from .stand_ins import STAND_INS


def available_methods() -> list[str]:
    from ..policies.registry import available_policies

    return sorted(set(available_policies()) | set(STAND_INS))


def resolve_checkpoint(path: str | os.PathLike) -> Path:
    """The checkpoint file ``path`` names: the file itself, or a run folder's best / last."""
    from ..training.checkpoint import resolve_checkpoint as resolve

    return resolve(path)


def resolve_device(device: str) -> str:
    if device == "auto":
        import torch

        return "cuda" if torch.cuda.is_available() else "cpu"
    return device


def load_policy(checkpoint_path: str | os.PathLike, device: str = "cpu"):
    """The policy saved at ``checkpoint_path`` (file or run folder), in eval mode on ``device``."""
    from ..training.checkpoint import load_policy as load_checkpoint_policy

    return load_checkpoint_policy(resolve_checkpoint(checkpoint_path), map_location=resolve_device(device))


@dataclass(frozen=True)
class PolicySpec:
    """What a worker needs to build its policy once (plain data: it crosses process boundaries).

    method: registered policy name or stand-in.  checkpoint: resolved file (None for stand-ins).
    device: torch device.  run: the run's label in result rows.
    weights: ``training.checkpoint.weights_digest`` of the checkpoint (None for stand-ins): a
        results folder resumes only rows of the same weights (a run trained again is another).
    precision: the policy's forward in rollouts, the trainer's option (``policies.precision``):
        "auto" (the default: bf16 where the device computes it natively, fp32 elsewhere),
        "fp32" or "bf16"; the policy applies it (``Policy.set_inference_precision``: MT-ACT
        casts its weights to bf16 once, the others autocast). On the 2-core Xeon, MT-ACT's forward
        on 4 envs took about half fp32's time with bf16 weights (autocast's per-call casts eat
        most of its gain at such a batch); ``training.benchmark --act`` times it.
        Weights are channels-last either way (oneDNN's fast convolution layout).
    """

    method: str
    checkpoint: str | None
    device: str = "cpu"
    run: str = ""
    precision: str = "auto"
    weights: str | None = None

    @property
    def batched(self) -> bool:
        """Whether the policy steps several envs per call (``act_batch``, no env access)."""
        if self.method in STAND_INS:
            cls = STAND_INS[self.method]
            return hasattr(cls, "act_batch") and not hasattr(cls, "bind_env")
        return True  # every registered policy implements ``Policy.act_batch``

    def build(self):
        """The policy, its ``inference_precision`` resolved from ``precision``."""
        if self.method in STAND_INS:
            return STAND_INS[self.method]()
        from ..policies.precision import resolve_precision

        policy = load_policy(self.checkpoint, self.device)
        import torch

        policy.to(memory_format=torch.channels_last)  # oneDNN's fast convolution layout
        policy.set_inference_precision(resolve_precision(self.precision, resolve_device(self.device)))
        return policy


def policy_spec(method: str | None, checkpoint: str | os.PathLike | None, device: str = "cpu",
                run: str | None = None) -> tuple[PolicySpec, dict]:
    """Check a method / checkpoint pair before anything runs; returns the spec and what the
    checkpoint says about the policy (``image_hw``, ``policy_name``; empty for stand-ins).

    Raises ValueError (unknown method, method / checkpoint mismatch) or FileNotFoundError.
    """
    if method is not None and method not in available_methods():
        raise ValueError(f"unknown method {method!r}; known methods: {available_methods()}")
    if method in STAND_INS:
        if checkpoint is not None:
            raise ValueError(f"method {method!r} is a stand-in and takes no checkpoint")
        return PolicySpec(method, None, device, run or method), {}
    if checkpoint is None:
        raise ValueError(f"method {method or '(from checkpoint)'} needs --checkpoint "
                         f"(stand-ins without one: {sorted(STAND_INS)})")
    path = resolve_checkpoint(checkpoint)
    from ..training.checkpoint import load_checkpoint, weights_digest

    ckpt = load_checkpoint(path, map_location="cpu")
    name = ckpt["policy_name"]
    if method is not None and name != method:
        raise ValueError(f"checkpoint {path} holds a {name!r} policy, not {method!r}")
    if name not in available_methods():
        raise ValueError(f"checkpoint {path} holds an unknown policy {name!r}; known: {available_methods()}")
    hw = (ckpt.get("policy_config") or {}).get("image_hw")
    info = {"policy_name": name, "image_hw": tuple(hw) if hw else None}
    label = run or (Path(checkpoint).name if Path(checkpoint).is_dir() else path.parent.name or path.stem)
    return PolicySpec(name, str(path.resolve()), device, label, weights=weights_digest(ckpt)), info
