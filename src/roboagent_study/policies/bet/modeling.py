"""BeT-like: a GPT over a window of FiLM-ed observation embeddings predicting a k-means action
cluster and a per-cluster residual offset (Behavior Transformer, with language conditioning).

::

    lang (B,384) ─► Linear ─► lang emb (B,D) ──┬─────────────────────────────┐
                                               │ FiLM γ, β (stages 2,3,4)    │ (lang_token)
                                               ▼                             │
    step k of the window (k = 1..T, T = obs_history):                        │
      4 images uint8 ─► /255, ImageNet norm ─► ResNet ─► average pool ─► concat views
                      (+ qpos, use_qpos) ─► Linear ─► one observation token  │
                                               │                             ▼
            [lang token, obs_1, ..., obs_T] + learned positions ─► causal GPT (a step sees
            the instruction and steps <= itself; steps before the episode start are hidden)
                                               │ output at obs_T
                             Linear ─► cluster logits (K) and offsets (K, 8)

    k* = nearest k-means centre to the true next action a (centres fitted on the training actions)
    loss = focal(logits, k*; gamma 2) + offset_loss_weight * MSE(offset[k*], a - centre[k*])

At execution a cluster k is drawn from softmax(logits / temperature) with the policy's own
seeded generator, and the action is centre[k] + offset[k]. The centres are a buffer of the
state dict (plain tensors in the checkpoint), fitted by ``prepare_for_training`` -- the trainer
calls it on a fresh run -- or by ``fit_clusters``. The policy keeps the last T observation
tokens (``blocks.ObservationHistory``), so each step encodes only its new observation.

Deviation from BeT's reference code, which supervises every step of the window: the batch
contract holds the current step's action only, so only the last step is supervised.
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
from roboagent_study.policies.bet.config import BeTConfig
from roboagent_study.policies.bet.kmeans import kmeans, nearest_center, training_actions
from roboagent_study.policies.blocks import (
    CausalTransformer,
    ImageNetNormalize,
    ObservationHistory,
    observation_window,
    window_attention_mask,
)
from roboagent_study.policies.mt_act.modeling import FiLMResNet
from roboagent_study.policies.registry import register_policy


def focal_loss(logits: Tensor, target: Tensor, gamma: float) -> Tensor:
    """Per-sample focal loss -(1 - p_t)^gamma log p_t (Lin et al. 2017): logits (B, K), target
    (B,) -> (B,). gamma = 0 is the cross-entropy."""
    logp = F.log_softmax(logits, dim=-1).gather(1, target[:, None]).squeeze(1)
    return -((1 - logp.exp()) ** gamma) * logp


class BeT(nn.Module):
    """The BeT-like network on normalised tensors (see the module diagram)."""

    def __init__(self, config: BeTConfig):
        super().__init__()
        self.config = c = config
        d = c.dim_model
        self.lang_proj = nn.Linear(c.lang_dim, d)
        self.normalize = ImageNetNormalize()
        self.backbone = FiLMResNet(c.backbone_widths, c.backbone_blocks, c.stem_maxpool, c.film_stages, d)
        obs_dim = c.n_cameras * self.backbone.out_channels + (c.qpos_dim if c.use_qpos else 0)
        self.obs_proj = nn.Linear(obs_dim, d)
        self.n_prefix = int(c.lang_token)
        self.pos = nn.Parameter(torch.randn(1, self.n_prefix + c.obs_history, d) * 0.02)
        self.transformer = CausalTransformer(c.n_layers, d, c.n_heads, c.dim_feedforward, c.dropout)
        self.head = nn.Linear(d, c.n_clusters * (1 + c.action_dim))

    def encode_frames(self, images: Tensor, qpos: Tensor, lang_emb: Tensor) -> Tensor:
        """One observation per row: uint8 images (N, V, 3, H, W), qpos (N, qpos_dim) normalised,
        lang_emb (N, D) -> observation tokens (N, 1, D)."""
        n, v = images.shape[:2]
        feat = self.backbone(self.normalize(images.flatten(0, 1)), lang_emb.repeat_interleave(v, dim=0))
        feat = feat.mean(dim=(2, 3)).view(n, -1)  # (N, V * C)
        if self.config.use_qpos:
            feat = torch.cat([feat, qpos], dim=1)
        return self.obs_proj(feat)[:, None]

    def decode(self, frames: Tensor, pad: Tensor, lang_emb: Tensor) -> tuple[Tensor, Tensor]:
        """frames (B, T, 1, D), pad (B, T), lang_emb (B, D) -> cluster logits (B, K) and
        offsets (B, K, action_dim) of the next action."""
        c = self.config
        b, t = frames.shape[:2]
        x = frames.flatten(1, 2)
        if self.n_prefix:
            x = torch.cat([lang_emb[:, None], x], dim=1)
        h = self.transformer(x + self.pos, window_attention_mask(self.n_prefix, t, 1, 0, pad))
        out = self.head(h[:, -1])
        logits, offsets = out.split([c.n_clusters, c.n_clusters * c.action_dim], dim=1)
        return logits, offsets.view(b, c.n_clusters, c.action_dim)

    def forward(self, images: Tensor, qpos: Tensor, pad: Tensor, lang: Tensor) -> tuple[Tensor, Tensor]:
        """Window of observations: images uint8 (B, T, V, 3, H, W), qpos (B, T, qpos_dim), pad
        (B, T), lang (B, lang_dim) -> logits (B, K), offsets (B, K, action_dim)."""
        b, t = images.shape[:2]
        lang_emb = self.lang_proj(lang)
        frames = self.encode_frames(images.flatten(0, 1), qpos.flatten(0, 1), lang_emb.repeat_interleave(t, dim=0))
        return self.decode(frames.view(b, t, *frames.shape[1:]), pad, lang_emb)


@register_policy
class BeTPolicy(Policy):
    """The BeT-like baseline behind the ``Policy`` interface.

    ``loss`` takes normalised batches with a window of ``obs_history`` observations and needs
    fitted clusters; ``act``/``act_batch`` take raw env observations, keep the last T
    observation tokens per env, sample a cluster and return centre + offset, un-normalised.
    """

    name = "bet"
    config_class = BeTConfig
    log_keys = ("focal", "offset_mse", "cluster_accuracy")

    def __init__(self, config: BeTConfig, norm_stats: Mapping[str, Any]):
        super().__init__(config, norm_stats)
        self.model = BeT(config)
        # The clusters are state, not weights: buffers, so the checkpoint carries them.
        self.register_buffer("cluster_centers", torch.zeros(config.n_clusters, config.action_dim))
        self.register_buffer("clusters_fitted", torch.tensor(False))
        self.history = ObservationHistory(config.obs_history)
        self.sampler = torch.Generator().manual_seed(config.sample_seed)

    # --- clusters ---------------------------------------------------------------------------
    def fit_clusters(self, actions) -> Tensor:
        """Fit the k-means centres on normalised actions (S, action_dim); returns them (K, A)."""
        c = self.config
        actions = torch.as_tensor(np.asarray(actions, dtype=np.float32))
        if actions.ndim != 2 or actions.shape[1] != c.action_dim:
            raise ValueError(f"cluster fit needs (S, action_dim={c.action_dim}) actions, got {tuple(actions.shape)}")
        centers = kmeans(actions, c.n_clusters, c.kmeans_iters, c.kmeans_seed)
        self.cluster_centers.copy_(centers)
        self.clusters_fitted.fill_(True)
        return self.cluster_centers

    def prepare_for_training(self, train_dataset) -> None:
        """Fit the clusters on ``train_dataset``'s actions, unless they are fitted already (a
        policy fine-tuned from a checkpoint keeps the clusters its heads were trained for)."""
        if bool(self.clusters_fitted):
            return
        c = self.config
        self.fit_clusters(training_actions(train_dataset, c.kmeans_max_samples, c.kmeans_seed))

    def _require_clusters(self) -> None:
        if not bool(self.clusters_fitted):
            raise ValueError("BeT's action clusters are not fitted: call prepare_for_training(train_dataset) "
                             "(the trainer does on a fresh run) or fit_clusters(actions) first")

    # --- training ---------------------------------------------------------------------------
    def check_batch(self, batch: Mapping[str, Tensor]) -> None:
        check_batch_shapes(batch, self.config)

    def loss(self, batch: Mapping[str, Tensor]) -> tuple[Tensor, dict[str, float]]:
        self.check_batch(batch)
        self._require_clusters()
        dev = self.device
        images, qpos, pad = observation_window(batch, self.config.obs_history)
        logits, offsets = self.model(images.to(dev), qpos.to(dev, torch.float32), pad.to(dev),
                                     batch[LANG].to(dev, torch.float32))
        action = batch[ACTIONS][:, 0].to(dev, torch.float32)  # (B, A)
        target = nearest_center(action, self.cluster_centers)  # (B,)
        rows = torch.arange(action.shape[0], device=dev)
        offset_err = (offsets[rows, target] - (action - self.cluster_centers[target])).pow(2).mean(dim=1)
        valid = (~batch[ACTION_PAD][:, 0].to(dev)).float()
        n_valid = valid.sum().clamp(min=1)
        focal = (focal_loss(logits, target, self.config.focal_gamma) * valid).sum() / n_valid
        offset_mse = (offset_err * valid).sum() / n_valid
        accuracy = ((logits.argmax(dim=1) == target).float() * valid).sum() / n_valid
        loss = focal + self.config.offset_loss_weight * offset_mse
        return loss, {"focal": float(focal.detach()), "offset_mse": float(offset_mse.detach()),
                      "cluster_accuracy": float(accuracy)}

    def backbone_parameters(self) -> list[nn.Parameter]:
        return list(self.model.backbone.parameters())

    # --- execution --------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the observation window (the sampling generator runs on across episodes)."""
        self.history.reset()

    def reseed_sampling(self, seed: int) -> None:
        """Restart the cluster-sampling generator at ``seed``."""
        self.sampler.manual_seed(int(seed))

    @torch.no_grad()
    def predict(self, obs: Mapping[str, Any]) -> tuple[Tensor, Tensor]:
        """Push one step of raw env observations into the window; normalised (logits (N, K),
        offsets (N, K, A)) of the next action, in eval mode (the training flag is restored)."""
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
                logits, offsets = self.model.decode(frames, pad, lang_emb)
            return logits.float(), offsets.float()
        finally:
            self.train(was_training)

    @torch.no_grad()
    def act_batch(self, obs: Mapping[str, Any]) -> np.ndarray:
        self._require_clusters()
        logits, offsets = self.predict(obs)
        t = self.config.sample_temperature
        if t == 0:
            k = logits.argmax(dim=1)
        else:
            probs = F.softmax(logits.float().cpu() / t, dim=1)
            k = torch.multinomial(probs, 1, generator=self.sampler).squeeze(1).to(logits.device)
        rows = torch.arange(k.shape[0], device=k.device)
        action = self.cluster_centers[k] + offsets[rows, k]
        return self.normalizer.unnormalize_action(action).cpu().numpy().astype(np.float32)
