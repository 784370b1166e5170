"""Checks shared by the policies' config dataclasses, so every policy words a bad value alike.

Each ``need_*`` raises a ValueError naming the field, the bad value and what was expected
(a bad config value is a ValueError whatever its type). ``as_tuples`` turns the list fields a
YAML or JSON file gives into the tuples the dataclasses hold.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any


def as_tuples(config: Any, names: Iterable[str]) -> None:
    """Fields ``names`` (and ``image_hw`` when set) of ``config`` made tuples."""
    for name in names:
        setattr(config, name, tuple(getattr(config, name)))
    if getattr(config, "image_hw", None) is not None:
        config.image_hw = tuple(config.image_hw)


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def need_ints(config: Any, names: Iterable[str], minimum: int = 1) -> None:
    """Every field of ``names`` an integer >= ``minimum``."""
    for name in names:
        value = getattr(config, name)
        if not _is_int(value) or value < minimum:
            raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")


def need_bools(config: Any, names: Iterable[str]) -> None:
    for name in names:
        value = getattr(config, name)
        if not isinstance(value, bool):
            raise ValueError(f"{name} must be true or false, got {value!r}")  # noqa: TRY004


def need_non_negative(config: Any, names: Iterable[str]) -> None:
    for name in names:
        value = getattr(config, name)
        if value < 0:
            raise ValueError(f"{name} must be >= 0, got {value}")


def need_next_step(chunk_size: int, who: str) -> None:
    """``chunk_size`` 1: the policy predicts the next action only (``who`` says which)."""
    if chunk_size != 1:
        raise ValueError(f"chunk_size must be 1 ({who} predicts the next action only), got {chunk_size}")


def need_image_hw(image_hw: Sequence[int] | None) -> None:
    if image_hw is not None and (len(image_hw) != 2 or any(not isinstance(v, int) or v < 1 for v in image_hw)):
        raise ValueError(f"image_hw must be (height, width) of positive ints, got {image_hw!r}")


def need_backbone(widths: Sequence[int], blocks: Sequence[int], film_stages: Sequence[int] = ()) -> None:
    """A ResNet of ``len(widths)`` stages; FiLM-ed stages numbered 1..stages."""
    if not widths or len(widths) != len(blocks):
        raise ValueError(f"backbone_widths {tuple(widths)} and backbone_blocks {tuple(blocks)} "
                         "must be non-empty and of equal length")
    if any(not _is_int(v) or v < 1 for v in (*widths, *blocks)):
        raise ValueError(f"backbone_widths {tuple(widths)} and backbone_blocks {tuple(blocks)} "
                         "must be positive integers")
    n_stages = len(widths)
    if any(s < 1 or s > n_stages for s in film_stages):
        raise ValueError(f"film_stages {tuple(film_stages)} must lie in 1..{n_stages}")


def need_attention(dim_model: int, n_heads: int, sine_2d: bool = False) -> None:
    """Heads divide the width; ``sine_2d``: the width also splits into sin/cos pairs per image axis."""
    if dim_model % n_heads:
        raise ValueError(f"dim_model={dim_model} must be divisible by n_heads={n_heads}")
    if sine_2d and dim_model % 4:
        raise ValueError(f"dim_model={dim_model} must be a multiple of 4 (the 2-D sine embedding gives "
                         "dim_model / 2 channels to each image axis, in sin/cos pairs)")


def need_dropout(dropout: float) -> None:
    if not 0.0 <= dropout < 1.0:
        raise ValueError(f"dropout must be in [0, 1), got {dropout}")


def need_choice(name: str, value: Any, choices: Sequence[Any]) -> None:
    if value not in choices:
        raise ValueError(f"{name} must be one of {tuple(choices)}, got {value!r}")
