"""Per-step visual imitation: the config, network and policy shared by the ``vil`` and ``cacti``
baselines, which predict the next action only (a chunk of one; no CVAE, no transformer).

::

    lang (B,384) ─► Linear ─► lang emb (B,L) ───────┬───────────────────────────────────┐
                                                    │ FiLM γ, β (film=True only)        │
                                                    ▼                                   │
    images (B,4,3,H,W) uint8 ─► /255, ImageNet norm ─► ResNet (shared by the 4 cameras)  │
        ─► per camera: spatial softmax (2K keypoint coordinates) or global average (C)  │
        ─► (camera_embed_dim set: shared Linear + LayerNorm) ─► 4 camera features ──┐   │
    qpos (B,7), normalised ──────────────────────────────────────────────────────┐  │   │
                                                                                 ▼  ▼   ▼
                                                concat [qpos, cameras, lang emb] ─► MLP ─► a_t (B,8)

    loss = L1 or MSE (``loss``) between a_t and the normalised next action (the chunk of 1)

The vision trunk is MT-ACT's ``FiLMResNet``, so with ``film=True`` the language enters the
backbone exactly as in MT-ACT. The subclasses (``policies.vil``, ``policies.cacti``) only choose
defaults and refuse settings that would make them another baseline.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import Tensor, nn

from roboagent_study.constants import ACTION_DIM, ARM_DOF, LANG_DIM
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
from roboagent_study.policies.blocks import ImageNetNormalize, SpatialSoftmax, mlp
from roboagent_study.policies.checks import (
    as_tuples,
    need_backbone,
    need_bools,
    need_choice,
    need_dropout,
    need_image_hw,
    need_ints,
    need_next_step,
)
from roboagent_study.policies.mt_act.modeling import FiLMResNet

POOLINGS = ("spatial_softmax", "avg")
LOSSES = ("l1", "mse")


@dataclass
class PerStepConfig:
    """Hyper-parameters of a per-step visual policy. The defaults are a CPU scale (72 x 128
    images, batch 8): MT-ACT's ``cpu_scale`` backbone (a quarter-width ResNet-18), so that the
    baselines see images with the same visual capacity as MT-ACT.

    Inputs and outputs
        action_dim: size of one action (7 joint targets + 1 gripper command).
        qpos_dim: size of the proprioception vector (7 arm joint positions).
        lang_dim: size of the instruction embedding (all-MiniLM-L6-v2: 384).
        n_cameras: number of camera views stacked in ``batch["images"]`` (4).
        image_hw: expected (height, width) of every view, or None to accept any size.
        chunk_size: must be 1: these policies predict the next action only. The field exists
            because the trainer builds the dataset with ``chunk_size=policy_config.chunk_size``.

    Vision backbone (MT-ACT's ResNet of BasicBlocks, ordinary BatchNorm, shared by all cameras)
        backbone_widths: channels of the stages; (64, 128, 256, 512) is ResNet-18.
        backbone_blocks: BasicBlocks per stage; (2, 2, 2, 2) is ResNet-18.
        stem_maxpool: keep the stem's max-pool (output stride 32: a 3 x 4 map from 72 x 128).

    Language conditioning (the instruction embedding is always used: these are multi-task)
        lang_embed_dim: size of the projected instruction embedding that is concatenated to the
            MLP input and, with ``film``, conditions the backbone.
        film: FiLM the backbone blocks of ``film_stages`` with the projected embedding, as MT-ACT.
        film_stages: 1-based ResNet stages whose blocks are FiLM-ed (MT-ACT: (2, 3, 4)); ignored
            when ``film`` is False.

    Features and head
        pooling: "spatial_softmax" (``n_keypoints`` expected keypoint coordinates per camera, as
            robomimic's visual BC) or "avg" (global average pooling: one C-vector per camera).
        n_keypoints: keypoints of the spatial softmax (its output is 2 * n_keypoints).
        camera_embed_dim: if set, each camera's pooled feature goes through a Linear + LayerNorm
            to this size (a compact per-view embedding); None uses the pooled feature as is.
        mlp_hidden: hidden sizes of the MLP from [qpos, cameras, lang emb] to the action.
        dropout: dropout after every hidden MLP layer.
        loss: "l1" or "mse" on the normalised next action.
    """

    action_dim: int = ACTION_DIM
    qpos_dim: int = ARM_DOF
    lang_dim: int = LANG_DIM
    n_cameras: int = 4
    image_hw: tuple[int, int] | None = None
    chunk_size: int = 1

    backbone_widths: tuple[int, ...] = (16, 32, 64, 128)
    backbone_blocks: tuple[int, ...] = (2, 2, 2, 2)
    stem_maxpool: bool = True

    lang_embed_dim: int = 64
    film: bool = True
    film_stages: tuple[int, ...] = (2, 3, 4)

    pooling: str = "spatial_softmax"
    n_keypoints: int = 32
    camera_embed_dim: int | None = None
    mlp_hidden: tuple[int, ...] = (256, 256)
    dropout: float = 0.0
    loss: str = "l1"

    def __post_init__(self) -> None:
        as_tuples(self, ("backbone_widths", "backbone_blocks", "film_stages", "mlp_hidden"))
        self._validate()

    def _validate(self) -> None:
        need_ints(self, ("action_dim", "qpos_dim", "lang_dim", "n_cameras", "chunk_size", "lang_embed_dim",
                         "n_keypoints"))
        need_next_step(self.chunk_size, "a per-step policy")
        need_bools(self, ("stem_maxpool", "film"))
        need_image_hw(self.image_hw)
        need_backbone(self.backbone_widths, self.backbone_blocks, self.film_stages if self.film else ())
        need_choice("pooling", self.pooling, POOLINGS)
        if self.camera_embed_dim is not None and (
            isinstance(self.camera_embed_dim, bool) or not isinstance(self.camera_embed_dim, int)
            or self.camera_embed_dim < 1
        ):
            raise ValueError(f"camera_embed_dim must be None or an integer >= 1, got {self.camera_embed_dim!r}")
        if any(isinstance(v, bool) or not isinstance(v, int) or v < 1 for v in self.mlp_hidden):
            raise ValueError(f"mlp_hidden must be positive integers, got {self.mlp_hidden}")
        need_dropout(self.dropout)
        need_choice("loss", self.loss, LOSSES)


class PerStepNet(nn.Module):
    """The per-step network on normalised tensors (see the module diagram)."""

    def __init__(self, config: PerStepConfig):
        super().__init__()
        self.config = c = config
        self.lang_proj = nn.Linear(c.lang_dim, c.lang_embed_dim)
        self.normalize_images = ImageNetNormalize()
        self.backbone = FiLMResNet(c.backbone_widths, c.backbone_blocks, c.stem_maxpool,
                                   c.film_stages if c.film else (), c.lang_embed_dim if c.film else None)
        channels = self.backbone.out_channels
        if c.pooling == "spatial_softmax":
            self.pool = SpatialSoftmax(channels, c.n_keypoints)
            feat_dim = self.pool.out_dim
        else:
            self.pool = nn.Sequential(nn.AdaptiveAvgPool2d(1), nn.Flatten())
            feat_dim = channels
        if c.camera_embed_dim is not None:
            self.camera_embed = nn.Sequential(nn.Linear(feat_dim, c.camera_embed_dim),
                                              nn.LayerNorm(c.camera_embed_dim))
            feat_dim = c.camera_embed_dim
        else:
            self.camera_embed = nn.Identity()
        self.head = mlp(c.qpos_dim + c.n_cameras * feat_dim + c.lang_embed_dim, c.mlp_hidden,
                        c.action_dim, c.dropout)

    def camera_features(self, images: Tensor, lang_emb: Tensor) -> Tensor:
        """uint8 images (B, V, 3, H, W), lang emb (B, L) -> features (B, V * F)."""
        b, v = images.shape[:2]
        x = self.normalize_images(images.flatten(0, 1))
        cond = lang_emb.repeat_interleave(v, dim=0) if self.config.film else None
        # The views go through the shared backbone as one batch, as in MT-ACT.
        feat = self.camera_embed(self.pool(self.backbone(x, cond)))  # (B*V, F)
        return feat.reshape(b, -1)

    def forward(self, images: Tensor, qpos: Tensor, lang: Tensor) -> Tensor:
        """images uint8 (B, V, 3, H, W), qpos (B, qpos_dim) normalised, lang (B, lang_dim)
        -> the normalised next action (B, action_dim)."""
        lang_emb = self.lang_proj(lang)
        x = torch.cat([qpos, self.camera_features(images, lang_emb), lang_emb], dim=1)
        return self.head(x)


class PerStepPolicy(Policy):
    """A ``PerStepNet`` behind the ``Policy`` interface; subclasses set ``name`` and
    ``config_class`` (a ``PerStepConfig`` subclass) and register themselves.

    ``loss`` takes normalised batches with a chunk of one; ``act_batch`` predicts a fresh action
    at every step from raw env observations (no action queue, so ``reset`` has nothing to forget).
    """

    config_class = PerStepConfig
    log_keys = ("l1", "mse")

    def __init__(self, config: PerStepConfig, norm_stats: Mapping[str, Any]):
        super().__init__(config, norm_stats)
        self.model = PerStepNet(config)

    # --- training ---------------------------------------------------------------------------
    def check_batch(self, batch: Mapping[str, Tensor]) -> None:
        check_batch_shapes(batch, self.config)

    def loss(self, batch: Mapping[str, Tensor]) -> tuple[Tensor, dict[str, float]]:
        self.check_batch(batch)
        dev = self.device
        target = batch[ACTIONS][:, 0].to(dev, torch.float32)
        pred = self.model(batch[IMAGES].to(dev), batch[QPOS].to(dev, torch.float32),
                          batch[LANG].to(dev, torch.float32))
        # The next action always exists in the data layer's samples; the mask is kept anyway.
        valid = (~batch[ACTION_PAD][:, 0].to(dev, torch.bool)).unsqueeze(-1).to(pred.dtype)
        n = (valid.sum() * pred.shape[-1]).clamp(min=1.0)
        err = pred - target
        l1 = (err.abs() * valid).sum() / n
        mse = (err.pow(2) * valid).sum() / n
        loss = l1 if self.config.loss == "l1" else mse
        return loss, {"l1": float(l1.detach()), "mse": float(mse.detach())}

    def backbone_parameters(self) -> list[nn.Parameter]:
        return list(self.model.backbone.parameters())

    # --- execution --------------------------------------------------------------------------
    def reset(self) -> None:
        """Nothing to forget: every step predicts from the current observation only."""

    @torch.no_grad()
    def predict_action(self, images: Tensor, qpos: Tensor, lang: Tensor) -> Tensor:
        """Normalised next action (N, action_dim) from uint8 images (N, V, 3, H, W), *normalised*
        qpos (N, qpos_dim) and lang (N, lang_dim), in eval mode (BatchNorm running statistics,
        no dropout); the training flag is restored after."""
        was_training = self.training
        self.eval()
        try:
            dev = self.device
            with self.inference_autocast():
                action = self.model(images.to(dev), qpos.to(dev, torch.float32), lang.to(dev, torch.float32))
        finally:
            self.train(was_training)
        return action.float()

    @torch.no_grad()
    def act_batch(self, obs: Mapping[str, Any]) -> np.ndarray:
        x = stack_observation(obs, batched=True)
        c = self.config
        if c.image_hw is not None and tuple(x[IMAGES].shape[-2:]) != c.image_hw:
            raise ValueError(
                f"observation images are {tuple(x[IMAGES].shape[-2:])} but the policy was "
                f"configured for image_hw={c.image_hw}"
            )
        qpos = self.normalizer.normalize_qpos(x[QPOS].to(self.device))
        action = self.normalizer.unnormalize_action(self.predict_action(x[IMAGES], qpos, x[LANG]))
        return action.cpu().numpy().astype(np.float32)


__all__ = ["LOSSES", "POOLINGS", "PerStepConfig", "PerStepNet", "PerStepPolicy"]
