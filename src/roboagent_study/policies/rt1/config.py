"""Configuration of the RT-1-like baseline (the paper's "RT1-like agent")."""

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
)


@dataclass
class RT1Config:
    """RT-1-like hyper-parameters. Defaults are the paper's scale (its RT-1 table in
    ``paper_numbers.yaml``: 6 layers, 8 heads of size 64, feed-forward 1024, dropout 0.1, 256
    action tokens) with MT-ACT's FiLM ResNet-18 as the image tokenizer; ``RT1Config.cpu_scale()``
    is the small version for a CPU budget.

    Inputs and outputs
        action_dim: size of one action (7 joint targets + 1 gripper command).
        qpos_dim: size of the proprioception vector (7 arm joint positions).
        lang_dim: size of the instruction embedding (all-MiniLM-L6-v2: 384).
        n_cameras: camera views stacked in ``batch["images"]`` (4).
        image_hw: expected (height, width) of every view, or None to accept any size.
        chunk_size: actions predicted per step; fixed at 1 (RT-1 predicts the next action).
            The field exists because the data layer reads it from every policy config.
        obs_history: T, the observations in the transformer's window (the current one last).
            RT-1's reference code uses 6.

    Image tokens (FiLM-ed ResNet, then TokenLearner; RT-1 uses a FiLM-ed EfficientNet-B3)
        backbone_widths: channels of the ResNet stages; (64, 128, 256, 512) is ResNet-18.
        backbone_blocks: BasicBlocks per stage; (2, 2, 2, 2) is ResNet-18.
        stem_maxpool: keep the ResNet stem's 3x3/2 max-pool (output stride 32).
        film_stages: 1-based stages whose blocks are FiLM-ed by the instruction, as in MT-ACT
            (the paper conditions both baselines with MT-ACT's FiLM); (2, 3, 4).
        tokens_per_image: tokens TokenLearner keeps per camera image (RT-1: 8).
        token_learner_hidden: hidden width of TokenLearner's attention MLP (RT-1: 64).
        use_qpos: add one proprioception token per frame. RT-1 reads images and language only
            (False); True gives it MT-ACT's joint positions too.

    Transformer (decoder-only, causal over the frames of the window)
        dim_model: width of every token (heads x head size: 8 x 64 = 512).
        n_heads: attention heads.
        dim_feedforward: hidden size of the feed-forward blocks (1024).
        n_layers: transformer layers (6).
        dropout: dropout in attention, residual and feed-forward paths.

    Action tokens
        n_bins: tokens per action dimension (RT-1: 256; the paper searched 64, 256, 512).
        action_low, action_high: the range binned, in *normalised* action units (standard
            deviations from the training mean); actions outside are clipped to it. RT-1 bins
            fixed per-dimension bounds of raw actions; here every dimension is already
            standardised, so one range serves all.
    """

    action_dim: int = ACTION_DIM
    qpos_dim: int = ARM_DOF
    lang_dim: int = LANG_DIM
    n_cameras: int = 4
    image_hw: tuple[int, int] | None = None
    chunk_size: int = 1
    obs_history: int = 6

    backbone_widths: tuple[int, ...] = (64, 128, 256, 512)
    backbone_blocks: tuple[int, ...] = (2, 2, 2, 2)
    stem_maxpool: bool = True
    film_stages: tuple[int, ...] = (2, 3, 4)
    tokens_per_image: int = 8
    token_learner_hidden: int = 64
    use_qpos: bool = False

    dim_model: int = 512
    n_heads: int = 8
    dim_feedforward: int = 1024
    n_layers: int = 6
    dropout: float = 0.1

    n_bins: int = 256
    action_low: float = -3.0
    action_high: float = 3.0

    def __post_init__(self) -> None:
        as_tuples(self, ("backbone_widths", "backbone_blocks", "film_stages"))
        self._validate()

    def _validate(self) -> None:
        need_ints(self, ("action_dim", "qpos_dim", "lang_dim", "n_cameras", "chunk_size", "obs_history",
                         "tokens_per_image", "token_learner_hidden", "dim_model", "n_heads", "dim_feedforward",
                         "n_layers", "n_bins"))
        need_bools(self, ("stem_maxpool", "use_qpos"))
        need_next_step(self.chunk_size, "RT-1")
        need_image_hw(self.image_hw)
        need_backbone(self.backbone_widths, self.backbone_blocks, self.film_stages)
        need_attention(self.dim_model, self.n_heads, sine_2d=True)
        need_dropout(self.dropout)
        if self.n_bins < 2:
            raise ValueError(f"n_bins must be >= 2, got {self.n_bins}")
        if not self.action_low < self.action_high:
            raise ValueError(f"action_low={self.action_low} must be below action_high={self.action_high}")

    @property
    def tokens_per_frame(self) -> int:
        """Tokens one observation contributes: TokenLearner's per camera (+ the qpos token)."""
        return self.n_cameras * self.tokens_per_image + int(self.use_qpos)

    @classmethod
    def paper_scale(cls, **overrides) -> RT1Config:
        """The paper's hyper-parameters (the defaults)."""
        return cls(**overrides)

    @classmethod
    def cpu_scale(cls, **overrides) -> RT1Config:
        """A version for a few CPU cores at 72 x 128 images.

        Deviation from the paper, for compute only: a quarter-width ResNet-18 with one block per
        stage (16..128 channels), width 128 (4 heads of 32), feed-forward 512, 2 layers and a
        window of 3 observations (every frame of the window goes through the backbone in
        training, so the window multiplies the step time). Tokens per image, action bins and
        the conditioning are the paper's. About 4 to 4.5 optimizer steps/s at batch 8 on one
        CPU thread, like MT-ACT's ``cpu_scale`` on the same machine; about 7 ms per ``act()``.
        """
        params = dict(
            image_hw=(72, 128),
            obs_history=3,
            backbone_widths=(16, 32, 64, 128),
            backbone_blocks=(1, 1, 1, 1),
            dim_model=128,
            n_heads=4,
            dim_feedforward=512,
            n_layers=2,
        )
        params.update(overrides)
        return cls(**params)
