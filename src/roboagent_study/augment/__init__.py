"""Semantic augmentation (paper, "Data Augmentation" and appendix "Details on Semantic Augmentations").

Offline and fully automatic: per frame, the robot mask from forward kinematics, the interaction
object's mask from a segmenter prompted at the end-effector, background regions that overlap
neither, each repainted from a text prompt and kept consistent through the trajectory. Actions
and proprioception are copied unchanged.

Modules: ``config`` (AugmentConfig), ``calibration`` (cameras), ``robot_mask`` (FK masks),
``segment`` (segmenters), ``inpaint`` (inpainters and prompts), ``tracking`` (temporal
consistency), ``pipeline`` (one trajectory), ``runner`` (a dataset, in parallel), ``metrics``
and ``measure`` (measuring against the simulator's segmentation), ``commands`` (CLI).
Heavy modules are not imported here.
"""

from .config import DEFAULT_OBJECT_PROMPTS, DEFAULT_PROMPTS, MODES, AugmentConfig

__all__ = ["AugmentConfig", "DEFAULT_PROMPTS", "DEFAULT_OBJECT_PROMPTS", "MODES"]
