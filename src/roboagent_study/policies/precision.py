"""Numeric precision of a policy's forward pass: fp32, or bf16 autocast where the hardware has it.

``precision`` is one of ``PRECISIONS``: "fp32"; "bf16" (``torch.autocast`` to bfloat16:
matrix products and convolutions in bf16, parameters, gradients and the optimizer in fp32);
"auto": bf16 where the device computes it natively (a CPU with AVX-512 BF16 / AMX, as oneDNN
reports it, or a CUDA GPU that supports it), fp32 elsewhere. The trainer and the rollouts
resolve it with ``resolve_precision`` and record what they used.
"""

from __future__ import annotations

import contextlib

import torch

PRECISIONS = ("auto", "fp32", "bf16")


def bf16_supported(device: str | torch.device = "cpu") -> bool:
    """Whether ``device`` computes bfloat16 natively (not emulated, which is slower than fp32)."""
    device = torch.device(device)
    if device.type == "cuda":
        return torch.cuda.is_available() and torch.cuda.is_bf16_supported()
    if device.type == "cpu":
        return bool(torch.backends.mkldnn.is_available() and torch.ops.mkldnn._is_mkldnn_bf16_supported())
    return False


def check_precision(precision: str) -> str:
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
    return precision


def resolve_precision(precision: str, device: str | torch.device = "cpu") -> str:
    """"fp32" or "bf16": what ``precision`` means on ``device`` ("auto" falls back to fp32 where
    bf16 is not native; an explicit "bf16" is honoured, emulated if need be)."""
    check_precision(precision)
    if precision == "auto":
        return "bf16" if bf16_supported(device) else "fp32"
    return precision


def autocast(precision: str, device: str | torch.device = "cpu"):
    """The context a forward pass runs in: ``torch.autocast`` to bf16, or nothing for fp32.
    ``precision`` must be resolved ("fp32" / "bf16")."""
    if precision == "fp32":
        return contextlib.nullcontext()
    if precision != "bf16":
        raise ValueError(f"autocast needs a resolved precision ('fp32' or 'bf16'), got {precision!r}")
    return torch.autocast(device_type=torch.device(device).type, dtype=torch.bfloat16)
