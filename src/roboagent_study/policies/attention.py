"""Transformer pieces at the CPU's pace, computing what ``nn.MultiheadAttention`` and
``nn.Dropout`` compute.

* ``Dropout``: inverted dropout whose keep mask comes from 64-bit random words cut into four
  16-bit draws each, since ``bernoulli_`` draws one word per element and was 14% of a CPU
  training step. Drop probability ``p`` is rounded to a multiple of 1/65536 (0.1 -> 0.100006).
* ``MultiheadAttention``: ``nn.MultiheadAttention`` (same parameters, initialisation and state
  dict keys, batch-first) whose forward calls ``scaled_dot_product_attention`` in inference,
  and the same math with ``Dropout`` on the attention weights in training, instead of the
  module's general path with its per-call reshapes.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

_INT64_MIN, _INT64_MAX = -(2**63), 2**63 - 1


def dropout_mask(shape: torch.Size, p: float, device, dtype: torch.dtype) -> Tensor:
    """Keep mask scaled by 1 / (1 - p), ``shape`` and ``dtype``; each entry is 0 with probability
    ``round(p * 65536) / 65536``."""
    n = 1
    for s in shape:
        n *= s
    words = torch.randint(_INT64_MIN, _INT64_MAX, ((n + 3) // 4,), dtype=torch.int64, device=device)
    draws = words.view(torch.int16)[:n].view(shape)  # uniform on [-32768, 32767]
    threshold = -32768 + round(p * 65536)
    return (draws >= threshold).to(dtype).mul_(1.0 / (1.0 - p))


class Dropout(nn.Module):
    """``nn.Dropout(p)`` with a cheaper mask (see the module docstring)."""

    def __init__(self, p: float = 0.5):
        super().__init__()
        if not 0.0 <= p < 1.0:
            raise ValueError(f"dropout probability must be in [0, 1), got {p!r}")
        self.p = p

    def forward(self, x: Tensor) -> Tensor:
        if not self.training or self.p == 0.0:
            return x
        return x * dropout_mask(x.shape, self.p, x.device, x.dtype)

    def extra_repr(self) -> str:
        return f"p={self.p}"


class MultiheadAttention(nn.MultiheadAttention):
    """Batch-first ``nn.MultiheadAttention`` with the forward described in the module docstring.
    Only what the transformers here use: packed q/k/v projections with bias, an optional key
    padding mask, no attention weights returned."""

    def __init__(self, d: int, heads: int, dropout: float = 0.0):
        super().__init__(d, heads, dropout=dropout, batch_first=True)

    def forward(self, query: Tensor, key: Tensor, value: Tensor, key_padding_mask: Tensor | None = None,
                need_weights: bool = False) -> tuple[Tensor, None]:
        """query (B, Sq, D), key / value (B, Sk, D), key_padding_mask (B, Sk) True = ignore
        -> ((B, Sq, D), None)."""
        if need_weights:
            raise ValueError("need_weights=True is not supported (no caller reads the weights)")
        b, sq, d = query.shape
        sk, h = key.shape[1], self.num_heads
        wq, wk, wv = self.in_proj_weight.chunk(3)
        bq, bk, bv = self.in_proj_bias.chunk(3)
        q = F.linear(query, wq, bq).view(b, sq, h, d // h).transpose(1, 2)
        k = F.linear(key, wk, bk).view(b, sk, h, d // h).transpose(1, 2)
        v = F.linear(value, wv, bv).view(b, sk, h, d // h).transpose(1, 2)
        if self.training and self.dropout > 0.0:
            scores = (q * (d // h) ** -0.5) @ k.transpose(-2, -1)  # (B, h, Sq, Sk)
            if key_padding_mask is not None:
                scores = scores.masked_fill(key_padding_mask[:, None, None, :], float("-inf"))
            attn = scores.softmax(dim=-1)
            attn = attn * dropout_mask(attn.shape, self.dropout, attn.device, attn.dtype)
            a = attn @ v
        else:
            mask = None if key_padding_mask is None else ~key_padding_mask[:, None, None, :]
            a = F.scaled_dot_product_attention(q, k, v, attn_mask=mask)
        return self.out_proj(a.transpose(1, 2).reshape(b, sq, d)), None
