"""MT-ACT: a language-conditioned CVAE action-chunking transformer (RoboAgent, after ACT).

::

                         training only                                 (z = 0 at inference)
    actions (B,H,8) ─► [CLS, (qpos), a_1..a_H] ─► CVAE encoder ─► CLS ─► mu, logvar ─► z (B,32)
                                                                                        │
    lang (B,384) ─► Linear ─► lang emb (B,D) ───────────┬──────────────────┐            │
                                                        │ FiLM γ, β        │            │
                                                        ▼ (stages 2,3,4)   │            │
    images (B,4,3,H,W) uint8 ─► /255, ImageNet norm ─► ResNet (shared by the 4 cameras)  │
                       ─► 1x1 conv to D ─► 4 feature maps side by side ─► image tokens  │
                                                                              │         │
    qpos (B,7) ─► Linear ─► qpos token ──┐                                    │         │
                                         ▼                                    ▼         ▼
            encoder input: [latent token = Linear(z), qpos token, lang token, image tokens]
                            + learned pos (3 extra tokens) / 2-D sine pos (image tokens)
                                         │
                               transformer encoder (n_encoder_layers)
                                         │ memory
            H learned queries ─► transformer decoder (n_decoder_layers) ─► Linear ─► (B,H,8)

    loss = L1(predicted chunk, true chunk; non-padded steps) + kl_weight * KL(q(z|a) || N(0, I))

With ``film=False`` (the paper's ablation) the backbone is unconditioned and the language
embedding is concatenated to the channels of every image token instead; the language token is
in the encoder input either way, as in the release.

``MTACT`` is the network on normalised tensors; ``MTACTPolicy`` wraps it in the ``Policy``
interface (batch checks, loss, normalisation of observations, chunk execution).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor, nn

from roboagent_study.policies.attention import Dropout, MultiheadAttention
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
from roboagent_study.policies.image_aug import random_shift
from roboagent_study.policies.mt_act.config import MTACTConfig
from roboagent_study.policies.registry import register_policy
from roboagent_study.policies.temporal_aggregation import ActionChunkExecutor

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


# ---------------------------------------------------------------------------------------------
# Vision: a ResNet of FiLM-able BasicBlocks
# ---------------------------------------------------------------------------------------------
class FiLMBasicBlock(nn.Module):
    """ResNet BasicBlock; with ``cond_dim`` set, FiLM after the second norm, before the add:
    ``out = (1 + gamma) * out + beta`` with (gamma, beta) = Linear(cond)."""

    def __init__(self, in_ch: int, out_ch: int, stride: int, cond_dim: int | None):
        super().__init__()
        self.conv1 = nn.Conv2d(in_ch, out_ch, 3, stride, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(out_ch)
        self.conv2 = nn.Conv2d(out_ch, out_ch, 3, 1, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(out_ch)
        self.downsample = None
        if stride != 1 or in_ch != out_ch:
            self.downsample = nn.Sequential(
                nn.Conv2d(in_ch, out_ch, 1, stride, bias=False), nn.BatchNorm2d(out_ch)
            )
        # Default nn.Linear init, as in the release (not zero): FiLM is active from the start.
        self.film = nn.Linear(cond_dim, 2 * out_ch) if cond_dim is not None else None

    def forward(self, x: Tensor, cond: Tensor | None = None) -> Tensor:
        """x (N, C_in, h, w), cond (N, cond_dim) -> (N, C_out, h', w')."""
        out = F.relu(self.bn1(self.conv1(x)))
        out = self.bn2(self.conv2(out))
        if self.film is not None:
            gamma, beta = self.film(cond).chunk(2, dim=1)
            out = (1 + gamma[:, :, None, None]) * out + beta[:, :, None, None]
        identity = x if self.downsample is None else self.downsample(x)
        return F.relu(out + identity)


class FiLMResNet(nn.Module):
    """ResNet-style trunk (stem 7x7/2 + optional max-pool, stages of BasicBlocks, first stage
    stride 1 and the others stride 2) without pooling head; returns the last feature map."""

    def __init__(self, widths, blocks, stem_maxpool: bool, film_stages, cond_dim: int | None):
        super().__init__()
        self.stem = nn.Sequential(
            nn.Conv2d(3, widths[0], 7, 2, 3, bias=False),
            nn.BatchNorm2d(widths[0]),
            nn.ReLU(inplace=True),
            nn.MaxPool2d(3, 2, 1) if stem_maxpool else nn.Identity(),
        )
        stages, in_ch = [], widths[0]
        for i, (width, n_blocks) in enumerate(zip(widths, blocks)):
            film_dim = cond_dim if (i + 1) in film_stages else None
            stage = [FiLMBasicBlock(in_ch, width, 1 if i == 0 else 2, film_dim)]
            stage += [FiLMBasicBlock(width, width, 1, film_dim) for _ in range(n_blocks - 1)]
            stages.append(nn.ModuleList(stage))
            in_ch = width
        self.stages = nn.ModuleList(stages)
        self.out_channels = in_ch
        for m in self.modules():  # torchvision's ResNet init
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")
            elif isinstance(m, nn.BatchNorm2d):
                nn.init.ones_(m.weight)
                nn.init.zeros_(m.bias)

    def forward(self, x: Tensor, cond: Tensor | None = None) -> Tensor:
        """x (N, 3, H, W) normalised images, cond (N, cond_dim) or None -> (N, C, h, w)."""
        x = self.stem(x)
        for stage in self.stages:
            for block in stage:
                x = block(x, cond)
        return x


# ---------------------------------------------------------------------------------------------
# Position embeddings
# ---------------------------------------------------------------------------------------------
def sine_embedding_2d(h: int, w: int, dim: int, device=None, temperature: float = 10000.0) -> Tensor:
    """DETR's normalised 2-D sine embedding: (h, w, dim), the first half encodes y, the second x."""
    n = dim // 2
    scale = 2 * math.pi
    y = torch.arange(1, h + 1, dtype=torch.float32, device=device) / (h + 1e-6) * scale
    x = torch.arange(1, w + 1, dtype=torch.float32, device=device) / (w + 1e-6) * scale
    dim_t = temperature ** (2 * (torch.arange(n, dtype=torch.float32, device=device) // 2) / n)

    def encode(v: Tensor) -> Tensor:  # (L,) -> (L, n), interleaved sin / cos
        p = v[:, None] / dim_t
        return torch.stack((p[:, 0::2].sin(), p[:, 1::2].cos()), dim=2).flatten(1)

    pos_y = encode(y)[:, None, :].expand(h, w, n)
    pos_x = encode(x)[None, :, :].expand(h, w, n)
    return torch.cat((pos_y, pos_x), dim=2)


def sine_embedding_1d(length: int, dim: int) -> Tensor:
    """The transformer's fixed sinusoid table (length, dim), as ACT's CVAE encoder uses."""
    pos = torch.arange(length, dtype=torch.float64)[:, None]
    i = torch.arange(dim, dtype=torch.float64)[None, :]
    angle = pos / torch.pow(10000.0, 2 * (i // 2) / dim)
    table = torch.where(i % 2 == 0, torch.sin(angle), torch.cos(angle))
    return table.float()


# ---------------------------------------------------------------------------------------------
# Transformer (DETR style: position embeddings are added to queries and keys in every layer)
# ---------------------------------------------------------------------------------------------
class _FeedForward(nn.Sequential):
    def __init__(self, d: int, ff: int, dropout: float):
        super().__init__(nn.Linear(d, ff), nn.ReLU(), Dropout(dropout), nn.Linear(ff, d))


class EncoderLayer(nn.Module):
    def __init__(self, d: int, heads: int, ff: int, dropout: float, pre_norm: bool):
        super().__init__()
        self.self_attn = MultiheadAttention(d, heads, dropout)
        self.ff = _FeedForward(d, ff, dropout)
        self.norm1, self.norm2 = nn.LayerNorm(d), nn.LayerNorm(d)
        self.drop1, self.drop2 = Dropout(dropout), Dropout(dropout)
        self.pre_norm = pre_norm

    def forward(self, x: Tensor, pos: Tensor, key_padding_mask: Tensor | None = None) -> Tensor:
        """x (B, S, D), pos broadcastable to x, key_padding_mask (B, S) True = ignore."""
        h = self.norm1(x) if self.pre_norm else x
        q = h + pos
        a = self.self_attn(q, q, h, key_padding_mask=key_padding_mask, need_weights=False)[0]
        x = x + self.drop1(a)
        if not self.pre_norm:
            x = self.norm1(x)
        h = self.norm2(x) if self.pre_norm else x
        x = x + self.drop2(self.ff(h))
        return x if self.pre_norm else self.norm2(x)


class DecoderLayer(nn.Module):
    def __init__(self, d: int, heads: int, ff: int, dropout: float, pre_norm: bool):
        super().__init__()
        self.self_attn = MultiheadAttention(d, heads, dropout)
        self.cross_attn = MultiheadAttention(d, heads, dropout)
        self.ff = _FeedForward(d, ff, dropout)
        self.norm1, self.norm2, self.norm3 = nn.LayerNorm(d), nn.LayerNorm(d), nn.LayerNorm(d)
        self.drop1, self.drop2, self.drop3 = Dropout(dropout), Dropout(dropout), Dropout(dropout)
        self.pre_norm = pre_norm

    def forward(self, x: Tensor, memory: Tensor, query_pos: Tensor, memory_pos: Tensor) -> Tensor:
        """x (B, H, D) queries, memory (B, S, D); the pos tensors broadcast to them."""
        h = self.norm1(x) if self.pre_norm else x
        q = h + query_pos
        x = x + self.drop1(self.self_attn(q, q, h, need_weights=False)[0])
        if not self.pre_norm:
            x = self.norm1(x)
        h = self.norm2(x) if self.pre_norm else x
        a = self.cross_attn(h + query_pos, memory + memory_pos, memory, need_weights=False)[0]
        x = x + self.drop2(a)
        if not self.pre_norm:
            x = self.norm2(x)
        h = self.norm3(x) if self.pre_norm else x
        x = x + self.drop3(self.ff(h))
        return x if self.pre_norm else self.norm3(x)


class Encoder(nn.Module):
    def __init__(self, n_layers: int, d: int, heads: int, ff: int, dropout: float, pre_norm: bool):
        super().__init__()
        self.layers = nn.ModuleList(EncoderLayer(d, heads, ff, dropout, pre_norm) for _ in range(n_layers))
        self.norm = nn.LayerNorm(d) if pre_norm else nn.Identity()  # DETR: final norm iff pre-norm

    def forward(self, x: Tensor, pos: Tensor, key_padding_mask: Tensor | None = None) -> Tensor:
        for layer in self.layers:
            x = layer(x, pos, key_padding_mask)
        return self.norm(x)


class Decoder(nn.Module):
    def __init__(self, n_layers: int, d: int, heads: int, ff: int, dropout: float, pre_norm: bool):
        super().__init__()
        self.layers = nn.ModuleList(DecoderLayer(d, heads, ff, dropout, pre_norm) for _ in range(n_layers))
        self.norm = nn.LayerNorm(d)

    def forward(self, x: Tensor, memory: Tensor, query_pos: Tensor, memory_pos: Tensor) -> Tensor:
        for layer in self.layers:
            x = layer(x, memory, query_pos, memory_pos)
        return self.norm(x)


# ---------------------------------------------------------------------------------------------
# The network
# ---------------------------------------------------------------------------------------------
class MTACT(nn.Module):
    """The MT-ACT network on normalised tensors (see the module diagram)."""

    def __init__(self, config: MTACTConfig):
        super().__init__()
        self.config = c = config
        d = c.dim_model

        # Language: one projection feeds both the FiLM layers and the language token.
        self.lang_proj = nn.Linear(c.lang_dim, d) if c.use_language else None

        # CVAE encoder over [CLS, (qpos), a_1..a_H].
        if c.use_vae:
            self.vae_cls = nn.Embedding(1, d)
            self.vae_action_proj = nn.Linear(c.action_dim, d)
            self.vae_qpos_proj = nn.Linear(c.qpos_dim, d) if c.vae_encode_qpos else None
            self.vae_encoder = Encoder(c.n_vae_encoder_layers, d, c.n_heads, c.dim_feedforward,
                                       c.dropout, c.pre_norm)
            self.vae_latent_proj = nn.Linear(d, 2 * c.latent_dim)
            n_vae_tokens = 1 + int(c.vae_encode_qpos) + c.chunk_size
            self.register_buffer("vae_pos", sine_embedding_1d(n_vae_tokens, d)[None], persistent=False)
        self.latent_out_proj = nn.Linear(c.latent_dim, d)

        # Vision.
        self.backbone = FiLMResNet(c.backbone_widths, c.backbone_blocks, c.stem_maxpool,
                                   c.film_stages if c.film else (), d if c.film else None)
        concat_dim = d if (c.use_language and not c.film) else 0
        self.image_proj = nn.Conv2d(self.backbone.out_channels + concat_dim, d, kernel_size=1)
        self.register_buffer("image_mean", torch.tensor(IMAGENET_MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("image_std", torch.tensor(IMAGENET_STD).view(1, 3, 1, 1), persistent=False)

        # Transformer over [latent, qpos, (lang), image tokens]; decoder with H learned queries.
        self.qpos_proj = nn.Linear(c.qpos_dim, d)
        self.n_extra_tokens = 3 if c.use_language else 2
        self.extra_pos = nn.Embedding(self.n_extra_tokens, d)
        self.encoder = Encoder(c.n_encoder_layers, d, c.n_heads, c.dim_feedforward, c.dropout, c.pre_norm)
        # first_layer_only_bug: the release builds 7 layers but reads the (normed) output of the
        # first one; the other six never influence the output, so building one is equivalent.
        n_dec = 1 if c.first_layer_only_bug else c.n_decoder_layers
        self.decoder = Decoder(n_dec, d, c.n_heads, c.dim_feedforward, c.dropout, c.pre_norm)
        self.query_pos = nn.Embedding(c.chunk_size, d)
        self.action_head = nn.Linear(d, c.action_dim)
        # The release also has an `is_pad_head` that no loss trains; it is left out.

    def encode_actions(self, qpos: Tensor, actions: Tensor, action_pad: Tensor) -> tuple[Tensor, Tensor]:
        """CVAE posterior q(z | actions[, qpos]): (mu, logvar), each (B, latent_dim)."""
        b = actions.shape[0]
        tokens = [self.vae_cls.weight.expand(b, 1, -1)]
        if self.vae_qpos_proj is not None:
            tokens.append(self.vae_qpos_proj(qpos)[:, None])
        tokens.append(self.vae_action_proj(actions))
        x = torch.cat(tokens, dim=1)
        n_keep = x.shape[1] - actions.shape[1]
        mask = torch.cat([action_pad.new_zeros(b, n_keep), action_pad], dim=1)  # padded steps ignored
        cls = self.vae_encoder(x, self.vae_pos, key_padding_mask=mask)[:, 0]
        mu, logvar = self.vae_latent_proj(cls).chunk(2, dim=1)
        return mu, logvar

    def image_tokens(self, images: Tensor, lang_emb: Tensor | None) -> tuple[Tensor, Tensor]:
        """uint8 images (B, V, 3, H, W) -> tokens (B, V*h*w, D) and their positions (1, V*h*w, D)."""
        c = self.config
        b, v = images.shape[:2]
        x = images.flatten(0, 1).to(self.image_mean.dtype).div_(255.0)  # the weights' dtype (bf16 weights in rollouts)
        x = (x - self.image_mean) / self.image_std
        cond = lang_emb.repeat_interleave(v, dim=0) if (c.film and lang_emb is not None) else None
        # All views go through the shared backbone as one batch, so BatchNorm's training
        # statistics pool the four cameras (the release runs the views one by one); at inference
        # both use the same running statistics.
        feat = self.backbone(x, cond)
        if c.use_language and not c.film:  # the ablation: concatenate language to every token
            lang_map = lang_emb.repeat_interleave(v, dim=0)[:, :, None, None]
            feat = torch.cat([feat, lang_map.expand(-1, -1, *feat.shape[2:])], dim=1)
        feat = self.image_proj(feat)  # (B*V, D, h, w)
        _, d, h, w = feat.shape
        # Views side by side along the width, as the release concatenates them.
        feat = feat.view(b, v, d, h, w).permute(0, 3, 1, 4, 2).reshape(b, h * v * w, d)
        if c.pos_embed_per_camera:  # the release: every view gets the same positions
            pos = sine_embedding_2d(h, w, d, feat.device).repeat(1, v, 1)
        else:  # default (a deviation): positions run across the joined views, so views differ
            pos = sine_embedding_2d(h, v * w, d, feat.device)
        return feat, pos.reshape(1, h * v * w, d).to(feat.dtype)

    def forward(
        self,
        images: Tensor,
        qpos: Tensor,
        lang: Tensor | None,
        actions: Tensor | None = None,
        action_pad: Tensor | None = None,
    ) -> tuple[Tensor, Tensor | None, Tensor | None]:
        """Predict an action chunk.

        Args:
            images: uint8 (B, V, 3, H, W). qpos: (B, qpos_dim), normalised.
            lang: (B, lang_dim) or None when ``use_language`` is False.
            actions, action_pad: (B, H, action_dim) and (B, H) during training; when given (and
                ``use_vae``) z is sampled from the CVAE posterior, otherwise z = 0.
        Returns:
            chunk (B, H, action_dim) normalised, and mu, logvar (B, latent_dim) or None.
        """
        c = self.config
        b = qpos.shape[0]
        lang_emb = self.lang_proj(lang) if c.use_language else None

        mu = logvar = None
        if c.use_vae and actions is not None:
            mu, logvar = self.encode_actions(qpos, actions, action_pad)
            z = mu + torch.exp(0.5 * logvar) * torch.randn_like(mu)
        else:
            z = qpos.new_zeros(b, c.latent_dim)

        extra = [self.latent_out_proj(z), self.qpos_proj(qpos)]
        if lang_emb is not None:
            extra.append(lang_emb)
        img, img_pos = self.image_tokens(images, lang_emb)
        tokens = torch.cat([torch.stack(extra, dim=1), img], dim=1)
        pos = torch.cat([self.extra_pos.weight[None], img_pos], dim=1)
        memory = self.encoder(tokens, pos)

        queries = memory.new_zeros(b, c.chunk_size, c.dim_model)
        hs = self.decoder(queries, memory, self.query_pos.weight[None], pos)
        return self.action_head(hs), mu, logvar


# ---------------------------------------------------------------------------------------------
# The policy
# ---------------------------------------------------------------------------------------------
@register_policy
class MTACTPolicy(Policy):
    """MT-ACT behind the ``Policy`` interface.

    ``loss`` takes normalised batches (the data layer normalises); ``act``/``act_batch`` take raw
    env observations, normalise the proprioception, predict a chunk with z = 0, execute it per
    ``config.execution`` and return un-normalised actions.
    """

    name = "mt_act"
    config_class = MTACTConfig
    log_keys = ("l1", "kld")

    def __init__(self, config: MTACTConfig, norm_stats: Mapping[str, Any]):
        super().__init__(config, norm_stats)
        self.model = MTACT(config)
        self.executor = ActionChunkExecutor(config.execution, config.chunk_size, config.temporal_agg_k)

    # --- training ---------------------------------------------------------------------------
    def check_batch(self, batch: Mapping[str, Tensor]) -> None:
        check_batch_shapes(batch, self.config, needs_lang=self.config.use_language)

    def loss(self, batch: Mapping[str, Tensor]) -> tuple[Tensor, dict[str, float]]:
        self.check_batch(batch)
        dev = self.device
        actions = batch[ACTIONS].to(dev, torch.float32)
        pad = batch[ACTION_PAD].to(dev, torch.bool)
        lang = batch[LANG].to(dev, torch.float32) if self.config.use_language else None
        images = batch[IMAGES].to(dev)
        if self.training and self.config.random_shift:  # training batches only (not validation)
            images = random_shift(images, self.config.random_shift)
        pred, mu, logvar = self.model(images, batch[QPOS].to(dev, torch.float32), lang, actions, pad)
        # The loss in fp32 also when the forward ran under bf16 autocast (no-op in fp32).
        pred = pred.float()
        mu, logvar = (None, None) if mu is None else (mu.float(), logvar.float())
        valid = (~pad).unsqueeze(-1).to(pred.dtype)
        # Mean over non-padded entries. The release multiplies by the mask and then averages over
        # all entries, padded ones included, which only rescales the L1 term per batch.
        l1 = ((pred - actions).abs() * valid).sum() / (valid.sum() * pred.shape[-1]).clamp(min=1.0)
        if mu is not None:
            kld = (-0.5 * (1 + logvar - mu.pow(2) - logvar.exp())).sum(dim=1).mean()
        else:
            kld = l1.new_zeros(())
        loss = l1 + self.config.kl_weight * kld
        return loss, {"l1": float(l1.detach()), "kld": float(kld.detach())}

    def backbone_parameters(self) -> list[nn.Parameter]:
        return list(self.model.backbone.parameters())

    # --- execution --------------------------------------------------------------------------
    def reset(self) -> None:
        self.executor.reset()

    def set_inference_precision(self, precision: str) -> None:
        """bf16: the network's weights become bf16 once (no autocast), which halved ``act`` at a
        4-env batch on the 2-core Xeon where autocast's per-call casts made it slower than fp32.
        The normaliser stays fp32; the policy is then for rollouts only (``loss`` needs fp32)."""
        super().set_inference_precision(precision)
        self.model.to(torch.bfloat16 if precision == "bf16" else torch.float32)

    def inference_autocast(self):
        return contextlib.nullcontext()  # the weights' dtype is the precision (see above)

    @torch.no_grad()
    def predict_chunk(self, images: Tensor, qpos: Tensor, lang: Tensor | None) -> Tensor:
        """Normalised chunk (N, H, action_dim) from uint8 images (N, V, 3, H, W), *normalised*
        qpos (N, qpos_dim) and lang (N, lang_dim), with z = 0 and the module in eval mode
        (BatchNorm running statistics, no dropout); the training flag is restored after."""
        was_training = self.training
        self.eval()
        try:
            dev, dtype = self.device, self.model.image_mean.dtype  # fp32, or bf16 for bf16 weights
            lang = lang.to(dev, dtype) if (lang is not None and self.config.use_language) else None
            with self.inference_autocast():
                chunk, _, _ = self.model(images.to(dev), qpos.to(dev, dtype), lang)
        finally:
            self.train(was_training)
        return chunk.float()  # fp32 also from bf16: the executor aggregates chunks

    @torch.no_grad()
    def act_batch(self, obs: Mapping[str, Any]) -> np.ndarray:
        chunk = None
        if self.executor.needs_chunk():
            x = stack_observation(obs, batched=True)
            c = self.config
            if c.image_hw is not None and tuple(x[IMAGES].shape[-2:]) != c.image_hw:
                raise ValueError(
                    f"observation images are {tuple(x[IMAGES].shape[-2:])} but the policy was "
                    f"configured for image_hw={c.image_hw}"
                )
            qpos = self.normalizer.normalize_qpos(x[QPOS].to(self.device))
            chunk = self.normalizer.unnormalize_action(self.predict_chunk(x[IMAGES], qpos, x[LANG]))
        action = self.executor.step(chunk)
        return action.cpu().numpy().astype(np.float32)
