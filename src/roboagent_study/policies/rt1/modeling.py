"""RT-1-like: FiLM-ed image tokens, TokenLearner, a causal transformer, discrete action tokens.

::

    lang (B,384) ─► Linear ─► lang emb (B,D) ──┐ FiLM γ, β (stages 2,3,4, as MT-ACT)
                                               ▼
    frame k of the window (k = 1..T, T = obs_history), each camera v = 1..4:
      image uint8 (3,H,W) ─► /255, ImageNet norm ─► ResNet ─► 1x1 conv to D ─► + 2-D sine pos
                          ─► TokenLearner ─► 8 tokens
      frame tokens: 4 x 8 image tokens (+ qpos token when use_qpos)
                                               │
    [frame_1 tokens, ..., frame_T tokens, A action queries] + learned positions
                                               │
          causal transformer (a frame sees frames <= itself; frames before the episode start
          are hidden; each action query sees every frame and itself)
                                               │
          action query j ─► Linear ─► logits over n_bins tokens of action dimension j

    loss = cross-entropy(logits, tokenizer.encode(next action)), mean over the 8 dimensions

At execution the most likely token of every dimension is decoded to its bin centre. The
policy keeps the encoded frames of the last T steps (``blocks.ObservationHistory``): a frame's
tokens depend on that frame and the instruction only, so each step encodes only the new frame.

Deviation from RT-1's reference code, which supervises the action of every step of the window:
the batch contract holds the current step's action only, so only the last step is supervised.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor, nn

from roboagent_study.policies.base import (
    ACTION_PAD,
    ACTIONS,
    IMAGES,
    LANG,
    QPOS,
    Policy,
    check_batch_shapes,
    stack_observation,
)
from roboagent_study.policies.blocks import (
    CausalTransformer,
    ImageNetNormalize,
    ObservationHistory,
    observation_window,
    window_attention_mask,
)
from roboagent_study.policies.mt_act.modeling import FiLMResNet, sine_embedding_2d
from roboagent_study.policies.registry import register_policy
from roboagent_study.policies.rt1.config import RT1Config
from roboagent_study.policies.rt1.tokenizer import ActionTokenizer


class TokenLearner(nn.Module):
    """TokenLearner (Ryoo et al. 2021, as RT-1 uses it): ``n_tokens`` soft spatial attention
    maps from an MLP over each position's features; each token is its map's weighted mean.

    (N, P, D) position features -> (N, n_tokens, D).
    """

    def __init__(self, dim: int, n_tokens: int, hidden: int):
        super().__init__()
        self.norm = nn.LayerNorm(dim)
        self.attention = nn.Sequential(nn.Linear(dim, hidden), nn.GELU(), nn.Linear(hidden, n_tokens))

    def forward(self, x: Tensor) -> Tensor:
        weights = self.attention(self.norm(x)).softmax(dim=1)  # (N, P, n_tokens), over positions
        return weights.transpose(1, 2) @ x


class RT1(nn.Module):
    """The RT-1-like network on normalised tensors (see the module diagram)."""

    def __init__(self, config: RT1Config):
        super().__init__()
        self.config = c = config
        d = c.dim_model
        self.lang_proj = nn.Linear(c.lang_dim, d)
        self.normalize = ImageNetNormalize()
        self.backbone = FiLMResNet(c.backbone_widths, c.backbone_blocks, c.stem_maxpool, c.film_stages, d)
        self.image_proj = nn.Conv2d(self.backbone.out_channels, d, kernel_size=1)
        self.token_learner = TokenLearner(d, c.tokens_per_image, c.token_learner_hidden)
        self.qpos_proj = nn.Linear(c.qpos_dim, d) if c.use_qpos else None
        self.action_queries = nn.Parameter(torch.randn(c.action_dim, d) * 0.02)
        self.pos = nn.Parameter(torch.randn(1, c.obs_history * c.tokens_per_frame + c.action_dim, d) * 0.02)
        self.transformer = CausalTransformer(c.n_layers, d, c.n_heads, c.dim_feedforward, c.dropout)
        self.head = nn.Linear(d, c.n_bins)

    def encode_frames(self, images: Tensor, qpos: Tensor, lang_emb: Tensor) -> Tensor:
        """One observation per row: uint8 images (N, V, 3, H, W), qpos (N, qpos_dim) normalised,
        lang_emb (N, D) -> frame tokens (N, tokens_per_frame, D)."""
        n, v = images.shape[:2]
        x = self.normalize(images.flatten(0, 1))
        feat = self.image_proj(self.backbone(x, lang_emb.repeat_interleave(v, dim=0)))  # (N*V, D, h, w)
        _, d, h, w = feat.shape
        # TokenLearner pools positions away; the sine embedding keeps where a feature was.
        feat = feat.flatten(2).transpose(1, 2) + sine_embedding_2d(h, w, d, feat.device).view(1, h * w, d)
        tokens = self.token_learner(feat).view(n, v * self.config.tokens_per_image, d)
        if self.qpos_proj is not None:
            tokens = torch.cat([tokens, self.qpos_proj(qpos)[:, None]], dim=1)
        return tokens

    def decode(self, frames: Tensor, pad: Tensor) -> Tensor:
        """frames (B, T, tokens_per_frame, D), pad bool (B, T) -> logits (B, action_dim, n_bins)."""
        c = self.config
        b, t, p, d = frames.shape
        x = torch.cat([frames.reshape(b, t * p, d), self.action_queries.expand(b, -1, -1)], dim=1)
        allowed = window_attention_mask(0, t, p, c.action_dim, pad)
        h = self.transformer(x + self.pos, allowed)
        return self.head(h[:, -c.action_dim:])

    def forward(self, images: Tensor, qpos: Tensor, pad: Tensor, lang: Tensor) -> Tensor:
        """Window of observations: images uint8 (B, T, V, 3, H, W), qpos (B, T, qpos_dim), pad
        (B, T), lang (B, lang_dim) -> logits (B, action_dim, n_bins) of the next action."""
        b, t = images.shape[:2]
        lang_emb = self.lang_proj(lang)
        frames = self.encode_frames(images.flatten(0, 1), qpos.flatten(0, 1), lang_emb.repeat_interleave(t, dim=0))
        return self.decode(frames.view(b, t, *frames.shape[1:]), pad)


@register_policy
class RT1Policy(Policy):
    """The RT-1-like baseline behind the ``Policy`` interface.

    ``loss`` takes normalised batches with a window of ``obs_history`` observations;
    ``act``/``act_batch`` take raw env observations, keep the last T encoded frames per env and
    return the decoded most likely action tokens, un-normalised.
    """

    name = "rt1"
    config_class = RT1Config
    log_keys = ("ce", "token_accuracy")

    def __init__(self, config: RT1Config, norm_stats: Mapping[str, Any]):
        super().__init__(config, norm_stats)
        self.model = RT1(config)
        self.tokenizer = ActionTokenizer(config.n_bins, config.action_low, config.action_high)
        self.history = ObservationHistory(config.obs_history)

    # --- training ---------------------------------------------------------------------------
    def check_batch(self, batch: Mapping[str, Tensor]) -> None:
        check_batch_shapes(batch, self.config)

    def loss(self, batch: Mapping[str, Tensor]) -> tuple[Tensor, dict[str, float]]:
        self.check_batch(batch)
        dev = self.device
        images, qpos, pad = observation_window(batch, self.config.obs_history)
        logits = self.model(images.to(dev), qpos.to(dev, torch.float32), pad.to(dev),
                            batch[LANG].to(dev, torch.float32))
        target = self.tokenizer.encode(batch[ACTIONS][:, 0].to(dev, torch.float32))  # (B, A)
        valid = ~batch[ACTION_PAD][:, 0].to(dev)
        ce = F.cross_entropy(logits.transpose(1, 2), target, reduction="none").mean(dim=1)  # (B,)
        n_valid = valid.sum().clamp(min=1)
        ce = (ce * valid).sum() / n_valid
        accuracy = ((logits.argmax(-1) == target).float().mean(dim=1) * valid).sum() / n_valid
        return ce, {"ce": float(ce.detach()), "token_accuracy": float(accuracy)}

    def backbone_parameters(self) -> list[nn.Parameter]:
        return list(self.model.backbone.parameters())

    # --- execution --------------------------------------------------------------------------
    def reset(self) -> None:
        self.history.reset()

    @torch.no_grad()
    def act_batch(self, obs: Mapping[str, Any]) -> np.ndarray:
        x = stack_observation(obs, batched=True)
        c = self.config
        if c.image_hw is not None and tuple(x[IMAGES].shape[-2:]) != c.image_hw:
            raise ValueError(f"observation images are {tuple(x[IMAGES].shape[-2:])} but the policy was "
                             f"configured for image_hw={c.image_hw}")
        dev = self.device
        was_training = self.training
        self.eval()  # BatchNorm running statistics, no dropout
        try:
            qpos = self.normalizer.normalize_qpos(x[QPOS].to(dev))
            with self.inference_autocast():
                lang_emb = self.model.lang_proj(x[LANG].to(dev))
                frames, pad = self.history.push(self.model.encode_frames(x[IMAGES].to(dev), qpos, lang_emb))
                tokens = self.model.decode(frames, pad).argmax(dim=-1)
        finally:
            self.train(was_training)
        action = self.normalizer.unnormalize_action(self.tokenizer.decode(tokens))
        return action.cpu().numpy().astype(np.float32)
