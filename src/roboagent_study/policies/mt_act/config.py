"""Configuration of MT-ACT, the multi-task action-chunking transformer of RoboAgent."""

from __future__ import annotations

from dataclasses import dataclass

from roboagent_study.constants import ACTION_DIM, ARM_DOF, LANG_DIM
from roboagent_study.policies.checks import (
    as_tuples,
    need_attention,
    need_backbone,
    need_bools,
    need_choice,
    need_dropout,
    need_image_hw,
    need_ints,
    need_non_negative,
)
from roboagent_study.policies.temporal_aggregation import EXECUTION_MODES


@dataclass
class MTACTConfig:
    """MT-ACT hyper-parameters. Defaults are the paper's scale (``paper_numbers.yaml``: width
    512, 8 heads, feed-forward 3200, 4 encoder / 7 decoder layers, dropout 0.1, chunk 20) with a
    ResNet-18 backbone trained from scratch; ``MTACTConfig.cpu_scale()`` is the small version
    recommended for a CPU budget.

    Inputs and outputs
        action_dim: size of one action (7 joint targets + 1 gripper command).
        qpos_dim: size of the proprioception vector (7 arm joint positions).
        lang_dim: size of the instruction embedding (all-MiniLM-L6-v2: 384).
        n_cameras: number of camera views stacked in ``batch["images"]`` (4).
        image_hw: expected (height, width) of every view, or None to accept any size. When set,
            a batch or an observation of another size raises a ValueError instead of silently
            producing a different number of image tokens than the model was trained with.
        chunk_size: H, the number of future actions predicted at every step (paper: 20).

    Vision backbone (a ResNet of BasicBlocks with ordinary BatchNorm, shared by all cameras)
        backbone_widths: channels of the stages; (64, 128, 256, 512) is ResNet-18.
        backbone_blocks: BasicBlocks per stage; (2, 2, 2, 2) is ResNet-18.
        stem_maxpool: keep the ResNet stem's 3x3/2 max-pool (output stride 32). Turning it off
            halves the output stride (16), i.e. four times more image tokens from small images.

    Language conditioning
        use_language: condition on the instruction embedding at all (False gives single-task
            ACT's inputs; then ``film`` must be False).
        film: FiLM the backbone with the projected instruction embedding (the paper). False is
            the paper's ablation: the projected embedding is concatenated to every image token's
            channels before the projection to the model width.
        film_stages: 1-based ResNet stages whose blocks are FiLM-ed; the release uses (2, 3, 4).

    Transformer
        dim_model: width of every token.
        n_heads: attention heads.
        dim_feedforward: hidden size of the feed-forward blocks.
        n_encoder_layers: layers of the transformer encoder over the observation tokens.
        n_decoder_layers: layers of the decoder whose queries are the H chunk steps.
        dropout: dropout in every transformer layer.
        pre_norm: LayerNorm before (True) or after (False, the release) attention / FFN.
        first_layer_only_bug: reproduce released ACT / MT-ACT, whose policy reads the output of
            the *first* decoder layer only (the other layers get no gradient). Then only one
            decoder layer is built, which computes the same function. Default False: use all.
        pos_embed_per_camera: False (default) computes one 2-D sine embedding over the
            width-concatenated feature maps, so tokens of different cameras get different
            positions; True repeats the same per-camera embedding for every view, as the release
            does (cameras are then distinguishable by content only).

    Training-time image augmentation (a deviation from the paper, which has none beyond its
    semantic augmentations)
        random_shift: every camera view of a training batch is shifted by a random integer offset
            of up to this many pixels along each axis, border repeated (DrQ's random shift,
            ``policies.image_aug``); 0 (the paper) turns it off. Validation and rollouts are
            never shifted.

    CVAE
        use_vae: encode the action chunk into a latent style z during training (the paper).
            False feeds a zero latent always (a deterministic policy, no KL term).
        latent_dim: size of z (32).
        n_vae_encoder_layers: layers of the CVAE encoder over [CLS, (qpos), actions] (4).
        vae_encode_qpos: also give the CVAE encoder the proprioception token, as single-task ACT
            does. The MT-ACT release gives it the CLS token and the action chunk only (False).
        kl_weight: weight of the KL term in the loss (10).

    Execution (see ``policies.temporal_aggregation``)
        execution: "temporal_aggregation" (the paper), "open_loop" (run the whole chunk, then
            re-plan) or "first_action" (re-plan every step, execute only the first action).
        temporal_agg_k: k in the aggregation weights exp(-k * i), i = 0 the oldest prediction.
    """

    action_dim: int = ACTION_DIM
    qpos_dim: int = ARM_DOF
    lang_dim: int = LANG_DIM
    n_cameras: int = 4
    image_hw: tuple[int, int] | None = None
    chunk_size: int = 20

    backbone_widths: tuple[int, ...] = (64, 128, 256, 512)
    backbone_blocks: tuple[int, ...] = (2, 2, 2, 2)
    stem_maxpool: bool = True

    use_language: bool = True
    film: bool = True
    film_stages: tuple[int, ...] = (2, 3, 4)

    dim_model: int = 512
    n_heads: int = 8
    dim_feedforward: int = 3200
    n_encoder_layers: int = 4
    n_decoder_layers: int = 7
    dropout: float = 0.1
    pre_norm: bool = False
    first_layer_only_bug: bool = False
    pos_embed_per_camera: bool = False

    random_shift: int = 0

    use_vae: bool = True
    latent_dim: int = 32
    n_vae_encoder_layers: int = 4
    vae_encode_qpos: bool = False
    kl_weight: float = 10.0

    execution: str = "temporal_aggregation"
    temporal_agg_k: float = 0.01

    def __post_init__(self) -> None:
        as_tuples(self, ("backbone_widths", "backbone_blocks", "film_stages"))
        self._validate()

    def _validate(self) -> None:
        need_ints(self, ("action_dim", "qpos_dim", "lang_dim", "n_cameras", "chunk_size", "dim_model", "n_heads",
                         "dim_feedforward", "n_encoder_layers", "n_decoder_layers", "latent_dim",
                         "n_vae_encoder_layers"))
        need_ints(self, ("random_shift",), minimum=0)
        need_bools(self, ("use_language", "film", "stem_maxpool", "pre_norm", "first_layer_only_bug",
                          "pos_embed_per_camera", "use_vae", "vae_encode_qpos"))
        need_image_hw(self.image_hw)
        need_backbone(self.backbone_widths, self.backbone_blocks, self.film_stages)
        if self.film and not self.use_language:
            raise ValueError("film=True needs use_language=True (FiLM conditions on language)")
        need_attention(self.dim_model, self.n_heads, sine_2d=True)
        need_dropout(self.dropout)
        need_non_negative(self, ("kl_weight", "temporal_agg_k"))
        need_choice("execution", self.execution, EXECUTION_MODES)

    @classmethod
    def paper_scale(cls, **overrides) -> MTACTConfig:
        """The paper's hyper-parameters (the defaults)."""
        return cls(**overrides)

    @classmethod
    def cpu_scale(cls, **overrides) -> MTACTConfig:
        """A version that trains in tens of minutes on a few CPU cores (72 x 128 images).

        Deviation from the paper, for compute only: a quarter-width ResNet-18 (16..128
        channels), width 256, feed-forward 1024, 2 encoder / 3 decoder layers and a 2-layer CVAE
        encoder (the transformer dominates the step time at this scale; the release's decoder
        effectively has one layer, see ``first_layer_only_bug``). Heads, chunk size, latent
        size, KL weight and the conditioning are the paper's. About 40 samples/s for forward +
        backward + AdamW on 2 CPU threads at batch 8, about 13 ms per ``act()``.
        """
        params = dict(
            image_hw=(72, 128),
            backbone_widths=(16, 32, 64, 128),
            dim_model=256,
            dim_feedforward=1024,
            n_encoder_layers=2,
            n_decoder_layers=3,
            n_vae_encoder_layers=2,
        )
        params.update(overrides)
        return cls(**params)
