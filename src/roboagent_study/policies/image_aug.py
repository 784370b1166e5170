"""Training-time image augmentation shared by the policies: random shifts of every camera view.

``random_shift`` is the augmentation of DrQ (Kostrikov et al. 2020) and of diffusion policy's
random crop, done on the uint8 images before the network: every view of every sample is
translated by an integer offset drawn uniformly in [-pad, pad] pixels along each axis, the
border pixels repeated into the gap (DrQ pads with "replicate" and crops back to the size).
Only training batches are shifted; validation and rollouts see the images as recorded.
The offsets come from torch's global generator, which the trainer seeds, so a run is repeatable.
"""

from __future__ import annotations

import torch
from torch import Tensor


def random_shift(images: Tensor, pad: int, generator: torch.Generator | None = None) -> Tensor:
    """Shift every image of ``images`` (..., C, H, W), any dtype, by its own random integer
    offset in [-pad, pad] along H and W, repeating the border ("replicate" padding, then a crop
    back to H x W). ``pad`` 0 returns ``images`` itself. The result has the input's shape/dtype."""
    if pad < 0:
        raise ValueError(f"random_shift pad must be >= 0 pixels, got {pad}")
    if pad == 0:
        return images
    *lead, c, h, w = images.shape
    x = images.reshape(-1, c, h, w)
    n = x.shape[0]
    dev = x.device
    dy = torch.randint(-pad, pad + 1, (n, 1), device=dev, generator=generator)
    dx = torch.randint(-pad, pad + 1, (n, 1), device=dev, generator=generator)
    rows = (torch.arange(h, device=dev)[None] + dy).clamp_(0, h - 1)  # (n, H): source row of each output row
    cols = (torch.arange(w, device=dev)[None] + dx).clamp_(0, w - 1)  # (n, W)
    idx = torch.arange(n, device=dev)[:, None, None]
    out = x.permute(0, 2, 3, 1)[idx, rows[:, :, None], cols[:, None, :]]  # (n, H, W, C)
    return out.permute(0, 3, 1, 2).contiguous().reshape(*lead, c, h, w)
