"""Network blocks shared by more than one policy (one place, imported by each policy package).

The vision trunk itself (``FiLMResNet``) lives with MT-ACT in ``policies.mt_act.modeling`` and is
imported from there.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from roboagent_study.policies.mt_act.modeling import IMAGENET_MEAN, IMAGENET_STD


# ---------------------------------------------------------------------------------------------
# Per-step visual policies (vil, cacti): image preprocessing, keypoint pooling, MLP heads
# ---------------------------------------------------------------------------------------------
class ImageNetNormalize(nn.Module):
    """uint8 images (..., 3, H, W) -> float, scaled to [0, 1] then ImageNet-normalised, as the
    MT-ACT release does. The buffers are not persistent (they are constants, not weights)."""

    def __init__(self):
        super().__init__()
        self.register_buffer("mean", torch.tensor(IMAGENET_MEAN).view(3, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor(IMAGENET_STD).view(3, 1, 1), persistent=False)

    def forward(self, images: Tensor) -> Tensor:
        return (images.float() / 255.0 - self.mean) / self.std


class SpatialSoftmax(nn.Module):
    """Keypoint pooling (Levine et al. 2016; robomimic's ``SpatialSoftmax``): a 1x1 conv gives
    ``n_keypoints`` maps, each is a softmax over its h*w positions, and the output is the
    expected (x, y) of every map in [-1, 1].

    (N, C, h, w) -> (N, 2 * n_keypoints), ordered (x_1, y_1, x_2, y_2, ...).
    """

    def __init__(self, in_channels: int, n_keypoints: int, learnable_temperature: bool = True):
        super().__init__()
        self.keypoints = nn.Conv2d(in_channels, n_keypoints, kernel_size=1)
        self.log_temperature = nn.Parameter(torch.zeros(()), requires_grad=learnable_temperature)
        self.out_dim = 2 * n_keypoints

    def forward(self, x: Tensor) -> Tensor:
        n, _, h, w = x.shape
        logits = self.keypoints(x).flatten(2) / self.log_temperature.exp()  # (N, K, h*w)
        attn = logits.softmax(dim=-1)
        ys = torch.linspace(-1.0, 1.0, h, device=x.device, dtype=x.dtype)
        xs = torch.linspace(-1.0, 1.0, w, device=x.device, dtype=x.dtype)
        grid_y, grid_x = torch.meshgrid(ys, xs, indexing="ij")
        ex = (attn * grid_x.reshape(1, 1, -1)).sum(-1)
        ey = (attn * grid_y.reshape(1, 1, -1)).sum(-1)
        return torch.stack([ex, ey], dim=-1).reshape(n, -1)


def mlp(in_dim: int, hidden: tuple[int, ...], out_dim: int, dropout: float = 0.0) -> nn.Sequential:
    """Linear -> ReLU (-> Dropout) for every hidden size, then a final Linear to ``out_dim``."""
    layers: list[nn.Module] = []
    for width in hidden:
        layers += [nn.Linear(in_dim, width), nn.ReLU()]
        if dropout > 0:
            layers.append(nn.Dropout(dropout))
        in_dim = width
    layers.append(nn.Linear(in_dim, out_dim))
    return nn.Sequential(*layers)


# ---------------------------------------------------------------------------------------------
# Window policies (rt1, bet): a causal (GPT) transformer over the frames of an observation
# window, its attention mask, the window from a batch, and the ring buffer act_batch keeps.
# ---------------------------------------------------------------------------------------------
class GPTBlock(nn.Module):
    """Pre-norm transformer block (minGPT's, as BeT uses): x + Attn(LN(x)), then x + MLP(LN(x))."""

    def __init__(self, d: int, heads: int, ff: int, dropout: float):
        super().__init__()
        if d % heads:
            raise ValueError(f"width {d} must be divisible by heads {heads}")
        self.heads, self.dropout = heads, dropout
        self.ln1, self.ln2 = nn.LayerNorm(d), nn.LayerNorm(d)
        self.qkv = nn.Linear(d, 3 * d)
        self.proj = nn.Linear(d, d)
        self.mlp = nn.Sequential(nn.Linear(d, ff), nn.GELU(), nn.Linear(ff, d), nn.Dropout(dropout))
        self.resid_drop = nn.Dropout(dropout)

    def forward(self, x: Tensor, allowed: Tensor) -> Tensor:
        """x (B, S, D); allowed bool (B or 1, 1, S, S), True where query s may attend to key s'."""
        b, s, d = x.shape
        q, k, v = self.qkv(self.ln1(x)).view(b, s, 3, self.heads, d // self.heads).permute(2, 0, 3, 1, 4)
        a = torch.nn.functional.scaled_dot_product_attention(
            q, k, v, attn_mask=allowed, dropout_p=self.dropout if self.training else 0.0)
        x = x + self.resid_drop(self.proj(a.transpose(1, 2).reshape(b, s, d)))
        return x + self.mlp(self.ln2(x))


class CausalTransformer(nn.Module):
    """A stack of ``GPTBlock`` and a final LayerNorm; the mask (``window_attention_mask``) makes
    it causal over the frames of an observation window."""

    def __init__(self, n_layers: int, d: int, heads: int, ff: int, dropout: float):
        super().__init__()
        self.blocks = nn.ModuleList(GPTBlock(d, heads, ff, dropout) for _ in range(n_layers))
        self.ln_f = nn.LayerNorm(d)
        self.apply(_gpt_init)

    def forward(self, x: Tensor, allowed: Tensor) -> Tensor:
        """x (B, S, D), allowed (B or 1, 1, S, S) -> (B, S, D)."""
        for block in self.blocks:
            x = block(x, allowed)
        return self.ln_f(x)


def _gpt_init(m: nn.Module) -> None:  # minGPT's initialisation
    if isinstance(m, nn.Linear):
        nn.init.normal_(m.weight, mean=0.0, std=0.02)
        if m.bias is not None:
            nn.init.zeros_(m.bias)
    elif isinstance(m, nn.LayerNorm):
        nn.init.ones_(m.weight)
        nn.init.zeros_(m.bias)


def window_attention_mask(
    n_prefix: int, n_frames: int, tokens_per_frame: int, n_readout: int, pad: Tensor | None = None
) -> Tensor:
    """The attention mask of a sequence ``[prefix, frame_1 .. frame_T, readout]``.

    A prefix token (e.g. the instruction) sees the prefix; a token of frame i sees the prefix and
    frames 1..i (causal over frames, all tokens of a frame see each other); a readout token sees
    the prefix, every frame and itself only (the readouts are predicted independently). With
    ``pad`` (B, T) True for frames before the episode start, those frames are hidden from every
    other frame and from the readouts (each still sees itself, so no row is empty).

    Returns bool (B or 1, 1, S, S), True where attention is allowed.
    """
    frame_of = torch.cat([
        torch.full((n_prefix,), -1),
        torch.arange(n_frames).repeat_interleave(tokens_per_frame),
        torch.full((n_readout,), n_frames),
    ])
    device = None if pad is None else pad.device
    frame_of = frame_of.to(device)
    s = frame_of.numel()
    allowed = frame_of[None, :] <= frame_of[:, None]  # (S query, S key)
    readout = frame_of == n_frames
    allowed &= ~(readout[None, :] & ~torch.eye(s, dtype=torch.bool, device=device))
    if pad is None:
        return allowed[None, None]
    key_pad = torch.zeros(pad.shape[0], s, dtype=torch.bool, device=device)
    key_pad[:, n_prefix:n_prefix + n_frames * tokens_per_frame] = pad.repeat_interleave(tokens_per_frame, dim=1)
    same_frame = frame_of[None, :] == frame_of[:, None]
    allowed = allowed[None] & ~(key_pad[:, None, :] & ~same_frame[None])
    return allowed[:, None]


def observation_window(batch, obs_history: int) -> tuple[Tensor, Tensor, Tensor]:
    """(images uint8 (B, T, V, 3, H, W), qpos (B, T, qpos_dim), pad bool (B, T)) from a batch:
    the ``history_*`` keys when ``obs_history`` > 1, else the current step as a window of one."""
    if obs_history == 1:
        images, qpos = batch["images"][:, None], batch["qpos"][:, None]
        return images, qpos, torch.zeros(qpos.shape[:2], dtype=torch.bool, device=qpos.device)
    return batch["history_images"], batch["history_qpos"], batch["history_pad"]


class ObservationHistory:
    """The last T per-step entries (e.g. encoded frames) of N envs stepped in lockstep.

    ``push`` appends one step and returns the window, oldest first, as training sees it: before
    T steps have been pushed, the first step fills the missing older slots and is marked padded
    (the data layer repeats an episode's first frame the same way). ``reset`` forgets it all.
    """

    def __init__(self, length: int):
        if length < 1:
            raise ValueError(f"history length must be >= 1, got {length}")
        self.length = length
        self._steps: list[Tensor] = []

    def reset(self) -> None:
        self._steps = []

    def __len__(self) -> int:
        return len(self._steps)

    def push(self, step: Tensor) -> tuple[Tensor, Tensor]:
        """step (N, ...) -> window (N, T, ...) and pad bool (N, T)."""
        if self._steps and self._steps[0].shape != step.shape:
            raise ValueError(
                f"observation batch changed from {tuple(self._steps[0].shape)} to {tuple(step.shape)} "
                "within an episode; call reset() between episodes")
        self._steps = (self._steps + [step])[-self.length:]
        n_missing = self.length - len(self._steps)
        window = torch.stack([self._steps[0]] * n_missing + self._steps, dim=1)
        pad = torch.arange(self.length, device=step.device) < n_missing
        return window, pad[None].expand(step.shape[0], -1)
