"""Configuration of the semantic augmenter (the ``augment`` section of ``params.yaml``)."""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

from ..constants import CAMERAS

#: Prompts in the spirit of the paper's hand-written ones ("fruits on a table", ...): surfaces
#: and scenes for the background, objects for the interaction object. They name no colour,
#: material or thing of the looks held out for evaluation (``sim.scenes.held_out_appearance``:
#: the L2 backgrounds and distractors, the L3 objects, the L4 kitchen), so the augmentation
#: cannot paint the test set's looks; variety comes from patterns (wood, stone, cloth, dots,
#: metal) and lightness. Checked by ``tests/augment/test_held_out_prompts.py``.
DEFAULT_PROMPTS: tuple[str, ...] = (
    "a wooden cutting board",
    "dark brown walnut wood",
    "light beige oak planks",
    "grey granite",
    "black stone",
    "beige linen cloth",
    "cream and black polka dotted fabric",
    "brushed silver steel",
)
DEFAULT_OBJECT_PROMPTS: tuple[str, ...] = (
    "a grey ceramic object",
    "a black metal object",
    "a silver steel object",
    "a beige porcelain object",
    "a wooden block",
    "a dark brown wooden object",
    "a cream and black polka dotted object",
    "a light grey marble object",
)
#: Augmentation modes (paper, appendix): repaint the object under manipulation, repaint the
#: background objects and surfaces around it, or both at once.
MODES = ("object", "background", "both")
#: Skills whose interaction object is a fixture's moving part (drawer, oven door, toaster lever).
FIXTURE_SKILLS = ("Slide-Open", "Slide-Close", "Flap-Open", "Flap-Close", "Plunge")
SEGMENTERS = ("region_growing", "sam")
INPAINTERS = ("procedural", "diffusion")


@dataclass
class AugmentConfig:
    """How trajectories are multiplied.

    n: augmented copies of every trajectory (the paper's "N augmentations per frame"); 0 writes
        nothing.
    fraction: share of the input files augmented, in (0, 1]: a file is chosen when a stable hash
        of its relative path falls below it, so the files of a smaller fraction are among those of
        a larger one. The analysis of a trajectory (masks, tracking) costs far more than painting
        its copies, so this is the knob that sets the stage's time.
    modes: the modes copies cycle through, from a per-trajectory start (``pipeline.plan_copy``);
        each of ``object``, ``background``, ``both``.
    prompts: text prompts for the background (one is drawn per copy).
    object_prompts: text prompts for the interaction object; empty = use ``prompts``.
    seed: base seed; the prompt, region choice and texture of copy ``k`` of a trajectory depend
        only on (seed, trajectory id, k), so a rerun reproduces every file.
    segmenter: ``region_growing`` (CPU, no weights) or ``sam`` (needs ``sam_checkpoint``).
    sam_checkpoint: path of a SegmentAnything checkpoint (``sam`` only).
    sam_model_type: SAM variant of the checkpoint: ``vit_b`` / ``vit_l`` / ``vit_h``.
    inpainter: ``procedural`` (no weights) or ``diffusion`` (needs ``diffusion_model``).
    diffusion_model: local folder of a diffusers inpainting pipeline (``diffusion`` only).
    device: torch device for the SAM / diffusion backends.
    cameras: cameras whose images are augmented (others are copied unchanged).
    calibration: JSON camera calibration (``augment.calibration.save_calibration``); None =
        the simulated kitchen's cameras.
    grasp_offset: metres beyond the end-effector site, along the approach axis, of the point the
        object is prompted at: the middle of the finger pads.
    gripper_threshold: ``ctrl_ee`` above this is a closed gripper (0 open ... 1 closed).
    depth_tolerance: metres; a robot-model pixel whose observed depth differs by more is hidden.
    robot_margin: pixels of robot-mask dilation that painting leaves alone. 0: the FK mask is
        exact to a pixel (IoU 0.99+), and a kept ring would show as a halo.
    object_margin: pixels around the object mask kept out of background regions.
    color_tol: largest Lab colour step inside one region (region growing).
    object_radius: metres; the object region stays inside this ball around the prompt.
    fixture_skills: skills (the trajectory's ``skill`` attribute) whose object is a fixture's
        moving part: a prompt point finds only its handle (object-mask IoU ~0.02), so the part
        is found by its motion instead (``segment.moving_part_masks``; needs depth).
    fixture_radius: metres; the moving part is looked for within this distance of the hand.
    min_region: smallest background region, as a fraction of the image.
    background_fraction: probability that a background region is repainted.
    max_track_gap: frames the object mask is carried by tracking alone before it is dropped.
    shading: share of the original image's lightness kept on painted surfaces (0 ... 1).
    workers: processes; 0 = every CPU core.
    overwrite: recompute outputs that exist (default: skip them, so a run resumes).
    suffix: output files are ``<stem><suffix><k:02d>.h5``.
    """

    n: int = 4
    modes: tuple[str, ...] = ("object", "background")
    prompts: tuple[str, ...] = DEFAULT_PROMPTS
    object_prompts: tuple[str, ...] = DEFAULT_OBJECT_PROMPTS
    seed: int = 0
    segmenter: str = "region_growing"
    sam_checkpoint: str | None = None
    sam_model_type: str = "vit_b"
    inpainter: str = "procedural"
    diffusion_model: str | None = None
    device: str = "cpu"
    cameras: tuple[str, ...] = CAMERAS
    calibration: str | None = None
    grasp_offset: float = 0.03
    gripper_threshold: float = 0.5
    depth_tolerance: float = 0.015
    robot_margin: int = 0
    object_margin: int = 0
    color_tol: float = 9.0
    object_radius: float = 0.12
    fixture_skills: tuple[str, ...] = FIXTURE_SKILLS
    fixture_radius: float = 0.5
    min_region: float = 0.004
    background_fraction: float = 0.6
    max_track_gap: int = 5
    shading: float = 0.85
    workers: int = 0
    fraction: float = 1.0
    overwrite: bool = False
    suffix: str = "_aug"

    def __post_init__(self) -> None:
        self.modes = tuple(self.modes)
        self.prompts = tuple(self.prompts)
        self.object_prompts = tuple(self.object_prompts) or self.prompts
        self.cameras = tuple(self.cameras)
        self.fixture_skills = tuple(self.fixture_skills)
        if isinstance(self.n, bool) or not isinstance(self.n, int) or self.n < 0:
            raise ValueError(f"n (augmented copies per trajectory) must be an int >= 0, got {self.n!r}")
        if not self.prompts:
            raise ValueError("prompts (the prompt bank) is empty; give at least one text prompt")
        for name in ("prompts", "object_prompts"):
            blank = [p for p in getattr(self, name) if not isinstance(p, str) or not p.strip()]
            if blank:
                raise ValueError(f"{name} holds empty or non-text prompts: {blank!r}")
        if not self.modes:
            raise ValueError(f"modes is empty; choose from {MODES}")
        bad = [m for m in self.modes if m not in MODES]
        if bad:
            raise ValueError(f"unknown augmentation modes {bad}; valid: {MODES}")
        from ..sim.tasks import SKILLS

        bad = [k for k in self.fixture_skills if k not in SKILLS]
        if bad:
            raise ValueError(f"unknown fixture_skills {bad}; valid skills: {SKILLS}")
        bad = [c for c in self.cameras if c not in CAMERAS]
        if bad or not self.cameras:
            raise ValueError(f"cameras must be a non-empty subset of {CAMERAS}, got {self.cameras}")
        if isinstance(self.fraction, bool) or not isinstance(self.fraction, (int, float)) or not (
                0.0 < self.fraction <= 1.0):
            raise ValueError(f"fraction (share of files augmented) must be in (0, 1], got {self.fraction!r}")
        if self.segmenter not in SEGMENTERS:
            raise ValueError(f"unknown segmenter backend {self.segmenter!r}; valid: {SEGMENTERS}")
        if self.inpainter not in INPAINTERS:
            raise ValueError(f"unknown inpainter backend {self.inpainter!r}; valid: {INPAINTERS}")
        if self.segmenter == "sam":
            if not self.sam_checkpoint:
                raise ValueError("segmenter 'sam' needs sam_checkpoint (the path of a SAM checkpoint)")
            if not Path(self.sam_checkpoint).is_file():
                raise FileNotFoundError(f"sam_checkpoint does not exist: {self.sam_checkpoint}")
        if self.inpainter == "diffusion":
            if not self.diffusion_model:
                raise ValueError("inpainter 'diffusion' needs diffusion_model (a local model folder)")
            if not Path(self.diffusion_model).exists():
                raise FileNotFoundError(f"diffusion_model does not exist: {self.diffusion_model}")
        if self.calibration is not None and not Path(self.calibration).is_file():
            raise FileNotFoundError(f"calibration file does not exist: {self.calibration}")
        for name in ("background_fraction", "shading"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {v}")
        for name in ("depth_tolerance", "color_tol", "object_radius", "fixture_radius", "min_region"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if not 0.0 < self.gripper_threshold < 1.0:
            raise ValueError(f"gripper_threshold must be in (0, 1), got {self.gripper_threshold}")
        for name in ("robot_margin", "object_margin", "max_track_gap", "workers"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        if not self.suffix or os.sep in self.suffix:
            raise ValueError(f"suffix must be a non-empty file-name part, got {self.suffix!r}")

    @property
    def num_workers(self) -> int:
        return self.workers or os.cpu_count() or 1

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, section: dict[str, Any] | None) -> AugmentConfig:
        """Build from a ``params.yaml`` section; unknown keys are an error (a typo stays visible)."""
        section = dict(section or {})
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(section) - known)
        if unknown:
            raise ValueError(f"unknown augment settings {unknown}; valid: {sorted(known)}")
        return cls(**section)
