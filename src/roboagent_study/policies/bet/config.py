"""Configuration of the BeT-like baseline (Behavior Transformer with language conditioning)."""

from __future__ import annotations

from dataclasses import dataclass

from roboagent_study.constants import ACTION_DIM, ARM_DOF, LANG_DIM
from roboagent_study.policies.checks import (
    as_tuples,
    need_attention,
    need_backbone,
    need_bools,
    need_dropout,
    need_image_hw,
    need_ints,
    need_next_step,
    need_non_negative,
)


@dataclass
class BeTConfig:
    """BeT-like hyper-parameters. Defaults are the paper's scale: its appendix says BeT used "a
    similar transformer implementation" as RT-1 (6 layers, 8 heads of size 64, feed-forward
    1024, dropout 0.1), clusters were searched over 64 / 256 / 512 (64 is BeT's kitchen
    default) and both baselines are conditioned by MT-ACT's FiLM. ``BeTConfig.cpu_scale()`` is
    the small version for a CPU budget.

    Inputs and outputs
        action_dim: size of one action (7 joint targets + 1 gripper command).
        qpos_dim: size of the proprioception vector (7 arm joint positions).
        lang_dim: size of the instruction embedding (all-MiniLM-L6-v2: 384).
        n_cameras: camera views stacked in ``batch["images"]`` (4).
        image_hw: expected (height, width) of every view, or None to accept any size.
        chunk_size: actions predicted per step; fixed at 1 (BeT predicts the next action).
            The field exists because the data layer reads it from every policy config.
        obs_history: T, the observations in the GPT's window (the current one last); BeT's
            kitchen window is 10.

    Observation embedding (one token per step)
        backbone_widths: channels of the ResNet stages; (64, 128, 256, 512) is ResNet-18.
        backbone_blocks: BasicBlocks per stage; (2, 2, 2, 2) is ResNet-18.
        stem_maxpool: keep the ResNet stem's 3x3/2 max-pool (output stride 32).
        film_stages: 1-based stages whose blocks are FiLM-ed by the instruction, as in MT-ACT.
            Each camera's feature map is average-pooled (BeT's visual variant pools ResNet
            features) and the views are concatenated.
        use_qpos: append the normalised joint positions to the pooled features (BeT's
            observations include the robot state).
        lang_token: also give the GPT the projected instruction as a first token that every
            step sees, like MT-ACT's language token; False conditions through FiLM only.

    Transformer (minGPT, causal over the steps of the window)
        dim_model: width of every token (8 heads x 64 = 512; BeT's kitchen model: 120).
        n_heads: attention heads.
        dim_feedforward: hidden size of the feed-forward blocks (1024).
        n_layers: transformer layers (6).
        dropout: dropout in attention, residual and feed-forward paths.

    Action clusters and heads
        n_clusters: k of the k-means over the training actions (searched: 64, 256, 512).
        kmeans_iters: Lloyd iterations (BeT: 50).
        kmeans_seed: seed of the k-means initialisation, re-seeding and subsample.
        kmeans_max_samples: at most this many training actions (a seeded subsample) are
            clustered, to bound the fit's time on large data.
        focal_gamma: gamma of the focal loss on the cluster logits (BeT: 2).
        offset_loss_weight: weight of the offset MSE (predicted offset of the true cluster vs.
            the action minus that cluster's centre, in normalised units).

    Execution
        sample_temperature: the cluster is drawn from softmax(logits / temperature) (BeT
            samples); 0 takes the most likely cluster instead.
        sample_seed: seed of the policy's own sampling generator, set when the policy is built,
            so a loaded checkpoint draws the same clusters for the same observations.
    """

    action_dim: int = ACTION_DIM
    qpos_dim: int = ARM_DOF
    lang_dim: int = LANG_DIM
    n_cameras: int = 4
    image_hw: tuple[int, int] | None = None
    chunk_size: int = 1
    obs_history: int = 10

    backbone_widths: tuple[int, ...] = (64, 128, 256, 512)
    backbone_blocks: tuple[int, ...] = (2, 2, 2, 2)
    stem_maxpool: bool = True
    film_stages: tuple[int, ...] = (2, 3, 4)
    use_qpos: bool = True
    lang_token: bool = True

    dim_model: int = 512
    n_heads: int = 8
    dim_feedforward: int = 1024
    n_layers: int = 6
    dropout: float = 0.1

    n_clusters: int = 64
    kmeans_iters: int = 50
    kmeans_seed: int = 0
    kmeans_max_samples: int = 100_000
    focal_gamma: float = 2.0
    offset_loss_weight: float = 1.0

    sample_temperature: float = 1.0
    sample_seed: int = 0

    def __post_init__(self) -> None:
        as_tuples(self, ("backbone_widths", "backbone_blocks", "film_stages"))
        self._validate()

    def _validate(self) -> None:
        need_ints(self, ("action_dim", "qpos_dim", "lang_dim", "n_cameras", "chunk_size", "obs_history", "dim_model",
                         "n_heads", "dim_feedforward", "n_layers", "n_clusters", "kmeans_iters",
                         "kmeans_max_samples"))
        need_ints(self, ("kmeans_seed", "sample_seed"), minimum=0)
        need_bools(self, ("stem_maxpool", "use_qpos", "lang_token"))
        need_next_step(self.chunk_size, "BeT")
        need_image_hw(self.image_hw)
        need_backbone(self.backbone_widths, self.backbone_blocks, self.film_stages)
        need_attention(self.dim_model, self.n_heads)
        need_dropout(self.dropout)
        need_non_negative(self, ("focal_gamma", "offset_loss_weight", "sample_temperature"))

    @classmethod
    def paper_scale(cls, **overrides) -> BeTConfig:
        """The paper's hyper-parameters (the defaults)."""
        return cls(**overrides)

    @classmethod
    def cpu_scale(cls, **overrides) -> BeTConfig:
        """A version for a few CPU cores at 72 x 128 images.

        Deviation from the paper, for compute only: a quarter-width ResNet-18 with one block per
        stage (16..128 channels), width 128 (4 heads of 32), feed-forward 512, 2 layers and a
        window of 4 observations (every frame of the window goes through the backbone in
        training). Clusters, focal loss, sampling and the conditioning are the paper's. About
        4 optimizer steps/s at batch 8 on one CPU thread, like MT-ACT's ``cpu_scale`` on the same
        machine; about 6 ms per ``act()``.
        """
        params = dict(
            image_hw=(72, 128),
            obs_history=4,
            backbone_widths=(16, 32, 64, 128),
            backbone_blocks=(1, 1, 1, 1),
            dim_model=128,
            n_heads=4,
            dim_feedforward=512,
            n_layers=2,
        )
        params.update(overrides)
        return cls(**params)
