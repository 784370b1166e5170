"""The small interface every policy speaks, and the pieces every policy shares.

A policy is an ``nn.Module`` built from a config dataclass and a normalisation-statistics dict:

* ``loss(batch) -> (loss, logs)`` for training (``forward`` is ``loss``, so DDP can wrap it),
* ``reset()`` at the start of every episode,
* ``act(obs) -> np.ndarray (action_dim,)`` for one environment, ``act_batch`` for several.

The batch contract (what the data layer's Dataset yields; a batch is its default collation):

==============  =========================  =====================================================
key             dtype, shape               meaning
==============  =========================  =====================================================
``images``      uint8 (B, 4, 3, H, W)      cameras in ``POLICY_CAMERA_ORDER`` (left, top, right,
                                           wrist)
``qpos``        float32 (B, 7)             joint positions, already normalised
``actions``     float32 (B, chunk, 8)      action chunk, normalised, zeros past the episode end
``action_pad``  bool (B, chunk)            True where the chunk runs past the episode end
``lang``        float32 (B, 384)           unit-norm instruction embedding
``task_index``  int64 (B,)                 task id (bookkeeping; MT-ACT does not read it)
==============  =========================  =====================================================

Only when the data's ``obs_history`` T > 1 (policies that read a window of observations: RT-1,
BeT), the steps t - T + 1 .. t, oldest first, the current step last:

==================  =========================  =================================================
key                 dtype, shape               meaning
==================  =========================  =================================================
``history_images``  uint8 (B, T, 4, 3, H, W)   the T observations' cameras (last = ``images``)
``history_qpos``    float32 (B, T, 7)          their joint positions, normalised (last = ``qpos``)
``history_pad``     bool (B, T)                True where a step lies before the episode start
                                               (its frame and qpos repeat the first step's)
==================  =========================  =================================================

Normalisation statistics travel as a plain dict ``{"action_mean": [8], "action_std": [8],
"qpos_mean": [7], "qpos_std": [7]}`` (the dict form of ``roboagent_study.data.dataset.NormStats``),
so checkpoints hold plain containers only.
"""

from __future__ import annotations

import abc
import dataclasses
from collections.abc import Iterable, Mapping
from typing import Any, ClassVar

import numpy as np
import torch
from torch import Tensor, nn

from roboagent_study.constants import POLICY_CAMERA_ORDER, QP_ARM, RGB_KEYS
from roboagent_study.policies.precision import autocast

# Batch keys (the contract above). Kept here until the data layer moves them to constants.py.
IMAGES = "images"
QPOS = "qpos"
ACTIONS = "actions"
ACTION_PAD = "action_pad"
LANG = "lang"
TASK_INDEX = "task_index"
HISTORY_IMAGES = "history_images"
HISTORY_QPOS = "history_qpos"
HISTORY_PAD = "history_pad"

#: Observation key the evaluator adds to the env observation: the (384,) instruction embedding.
OBS_LANG = "lang"

NORM_STATS_KEYS = ("action_mean", "action_std", "qpos_mean", "qpos_std")


# ---------------------------------------------------------------------------------------------
# Config helpers
# ---------------------------------------------------------------------------------------------
def _is_tuple_field(field: dataclasses.Field) -> bool:
    return "tuple" in str(field.type)


def config_from_dict(config_class: type, params: Mapping[str, Any] | None):
    """Build ``config_class`` from a params dict; unknown keys raise a ValueError listing the
    valid ones. Lists become tuples for tuple fields, so a JSON/YAML round trip is lossless."""
    params = dict(params or {})
    valid = [f.name for f in dataclasses.fields(config_class)]
    unknown = sorted(set(params) - set(valid))
    if unknown:
        raise ValueError(
            f"unknown {config_class.__name__} option(s) {unknown}; valid options: {valid}"
        )
    kwargs = {}
    for f in dataclasses.fields(config_class):
        if f.name in params:
            value = params[f.name]
            if _is_tuple_field(f) and isinstance(value, list):
                value = tuple(value)
            kwargs[f.name] = value
    return config_class(**kwargs)


def config_to_dict(config) -> dict[str, Any]:
    """The plain-container (JSON-friendly) form of a config dataclass: tuples become lists."""

    def plain(v):
        if isinstance(v, (tuple, list)):
            return [plain(x) for x in v]
        return v

    return {f.name: plain(getattr(config, f.name)) for f in dataclasses.fields(config)}


# ---------------------------------------------------------------------------------------------
# Normalisation
# ---------------------------------------------------------------------------------------------
def validate_norm_stats(stats: Mapping[str, Any], action_dim: int, qpos_dim: int) -> dict:
    """Check a norm-stats dict against the policy's dimensions; return it as float lists."""
    if hasattr(stats, "to_dict") and not isinstance(stats, Mapping):
        stats = stats.to_dict()  # tolerate the NormStats object itself
    if not isinstance(stats, Mapping):
        raise ValueError(f"norm stats must be a dict with keys {NORM_STATS_KEYS}, got {type(stats)}")
    missing = [k for k in NORM_STATS_KEYS if k not in stats]
    if missing:
        raise ValueError(f"norm stats lack {missing}; expected keys {list(NORM_STATS_KEYS)}")
    out = {}
    for key in NORM_STATS_KEYS:
        values = np.asarray(stats[key], dtype=np.float64).reshape(-1)
        want = action_dim if key.startswith("action") else qpos_dim
        if values.shape[0] != want:
            what = "action_dim" if key.startswith("action") else "qpos_dim"
            raise ValueError(
                f"norm stats {key!r} has {values.shape[0]} entries but the policy config has "
                f"{what}={want} (data of another action/proprioception size?)"
            )
        if not np.all(np.isfinite(values)):
            raise ValueError(f"norm stats {key!r} has non-finite values: {values.tolist()}")
        if key.endswith("std") and np.any(values <= 0):
            raise ValueError(f"norm stats {key!r} must be positive, got {values.tolist()}")
        out[key] = [float(v) for v in values]
    return out


class Normalizer(nn.Module):
    """Mean/std normalisation of proprioception and actions with small tensors.

    The buffers are not persistent: the checkpoint carries the stats dict itself, which is the
    single source of truth, and the policy rebuilds these tensors from it.
    """

    def __init__(self, stats: Mapping[str, list[float]]):
        super().__init__()
        for key in NORM_STATS_KEYS:
            self.register_buffer(key, torch.tensor(stats[key], dtype=torch.float32), persistent=False)

    def normalize_qpos(self, qpos: Tensor) -> Tensor:
        return (qpos - self.qpos_mean) / self.qpos_std

    def normalize_action(self, action: Tensor) -> Tensor:
        return (action - self.action_mean) / self.action_std

    def unnormalize_action(self, action: Tensor) -> Tensor:
        return action * self.action_std + self.action_mean


# ---------------------------------------------------------------------------------------------
# Observations
# ---------------------------------------------------------------------------------------------
def stack_observation(obs: Mapping[str, Any], batched: bool) -> dict[str, Tensor]:
    """Env observation(s) -> policy tensors (qpos *not* yet normalised).

    Args:
        obs: ``rgb_left/rgb_top/rgb_right/rgb_wrist`` uint8 (H, W, 3), ``qp_arm`` (7,) and
            ``lang`` (384,); with ``batched=True`` every entry has a leading env dimension N.
            ``qp_ee`` may be present and is ignored: the released MT-ACT proprioception is the
            7 arm joints only.
    Returns:
        ``images`` uint8 (N, 4, 3, H, W) in ``POLICY_CAMERA_ORDER``, ``qpos`` float32 (N, 7),
        ``lang`` float32 (N, 384).
    """
    needed = [RGB_KEYS[c] for c in POLICY_CAMERA_ORDER] + [QP_ARM, OBS_LANG]
    missing = [k for k in needed if k not in obs]
    if missing:
        raise ValueError(f"observation lacks {missing} (has {sorted(obs)})")
    cams = []
    for cam in POLICY_CAMERA_ORDER:
        img = np.asarray(obs[RGB_KEYS[cam]])
        if not batched:
            img = img[None]
        if img.ndim != 4 or img.shape[-1] != 3:
            raise ValueError(f"{RGB_KEYS[cam]} must be (H, W, 3) per env, got {img.shape[1:]}")
        if img.dtype != np.uint8:
            raise ValueError(f"{RGB_KEYS[cam]} must be uint8, got {img.dtype}")
        cams.append(torch.from_numpy(np.ascontiguousarray(img)).permute(0, 3, 1, 2))
    qpos = torch.as_tensor(np.asarray(obs[QP_ARM], dtype=np.float32))
    lang = torch.as_tensor(np.asarray(obs[OBS_LANG], dtype=np.float32))
    if not batched:
        qpos, lang = qpos[None], lang[None]
    return {IMAGES: torch.stack(cams, dim=1), QPOS: qpos, LANG: lang}


# ---------------------------------------------------------------------------------------------
# The interface
# ---------------------------------------------------------------------------------------------
class Policy(nn.Module, abc.ABC):
    """Base class of every registered policy.

    Subclasses set ``name`` (the registry key), ``config_class`` (a dataclass built by
    ``config_from_dict``) and ``log_keys`` (the names in the logs dict ``loss`` returns), and
    implement ``loss``, ``reset`` and ``act_batch``.
    """

    name: ClassVar[str] = ""
    config_class: ClassVar[type]
    log_keys: ClassVar[tuple[str, ...]] = ()
    #: Precision of the network forward in ``act`` / ``act_batch`` ("fp32" or "bf16"), set by
    #: whoever builds the policy for rollouts (``evaluation.policy_loader``); the trainer
    #: autocasts the training forward itself.
    inference_precision: str = "fp32"

    def __init__(self, config, norm_stats: Mapping[str, Any]):
        super().__init__()
        if not isinstance(config, self.config_class):
            raise TypeError(f"{type(self).__name__} needs a {self.config_class.__name__}")
        self.config = config
        self.norm_stats = validate_norm_stats(norm_stats, config.action_dim, config.qpos_dim)
        self.normalizer = Normalizer(self.norm_stats)

    # --- training ---------------------------------------------------------------------------
    def forward(self, batch: Mapping[str, Tensor]) -> tuple[Tensor, dict[str, float]]:
        """Same as ``loss``: lets ``DistributedDataParallel`` wrap the policy."""
        return self.loss(batch)

    @abc.abstractmethod
    def loss(self, batch: Mapping[str, Tensor]) -> tuple[Tensor, dict[str, float]]:
        """Scalar training loss on a batch (the contract in the module docstring) and a dict of
        floats to log (keys ``log_keys``)."""

    def check_batch(self, batch: Mapping[str, Tensor]) -> None:
        """Raise a ValueError when a batch does not fit this policy's config (default: none)."""

    def backbone_parameters(self) -> list[nn.Parameter]:
        """Parameters that take the trainer's ``backbone_lr`` (default: none)."""
        return []

    def prepare_for_training(self, train_dataset) -> None:
        """Fit state that comes from the training data rather than from gradients (BeT's
        k-means action clusters), before the first step. The trainer calls it once on a fresh
        run (a resumed run reloads that state from its checkpoint). Default: nothing."""

    # --- execution --------------------------------------------------------------------------
    @abc.abstractmethod
    def reset(self) -> None:
        """Forget the state of the last episode (action queues, aggregation buffers)."""

    @abc.abstractmethod
    def act_batch(self, obs: Mapping[str, Any]) -> np.ndarray:
        """Actions (N, action_dim), un-normalised, for N environments stepped in lockstep."""

    def act(self, obs: Mapping[str, Any]) -> np.ndarray:
        """The action (action_dim,) for one environment's observation dict."""
        batched = {k: (np.asarray(v)[None] if k in _OBS_ARRAY_KEYS else v) for k, v in obs.items()}
        return self.act_batch(batched)[0]

    def set_inference_precision(self, precision: str) -> None:
        """Run ``act``'s network forward in ``precision`` ("fp32" or "bf16", resolved): by default
        bf16 autocast (``inference_autocast``). A policy may instead hold bf16 weights, cast once
        (MT-ACT: autocast's per-call weight casts cost more than they save at a rollout's batch)."""
        if precision not in ("fp32", "bf16"):
            raise ValueError(f"inference precision must be 'fp32' or 'bf16' (resolved), got {precision!r}")
        self.inference_precision = precision

    def inference_autocast(self):
        """The context ``act``'s network forward runs in (``inference_precision``); outputs are
        cast back to fp32 before anything else (chunk aggregation, sampling) uses them."""
        return autocast(self.inference_precision, self.device)

    # --- bookkeeping ------------------------------------------------------------------------
    def config_dict(self) -> dict[str, Any]:
        return config_to_dict(self.config)

    @property
    def device(self) -> torch.device:
        for p in self.parameters():
            return p.device
        return torch.device("cpu")


_OBS_ARRAY_KEYS = frozenset([RGB_KEYS[c] for c in POLICY_CAMERA_ORDER] + [QP_ARM, OBS_LANG])


def check_shape(name: str, tensor: Tensor, expected: Iterable[int | None], meaning: str) -> None:
    """ValueError unless ``tensor.shape`` matches ``expected`` (None = any size)."""
    expected = tuple(expected)
    shape = tuple(tensor.shape)
    ok = len(shape) == len(expected) and all(e is None or e == s for e, s in zip(expected, shape))
    if not ok:
        want = "(" + ", ".join("*" if e is None else str(e) for e in expected) + ")"
        raise ValueError(f"batch[{name!r}] has shape {shape}, expected {want}: {meaning}")


def check_batch_shapes(batch: Mapping[str, Tensor], config: Any, needs_lang: bool = True) -> None:
    """ValueError unless ``batch`` fits a policy's ``config`` (fields n_cameras, image_hw,
    qpos_dim, action_dim, lang_dim, chunk_size and, for window policies, obs_history), naming
    what is off."""
    c, t = config, getattr(config, "obs_history", 1)
    keys = ["images", "qpos", "actions", "action_pad"] + (["lang"] if needs_lang else [])
    if t > 1:
        keys += ["history_images", "history_qpos", "history_pad"]
    missing = [k for k in keys if k not in batch]
    if missing:
        hint = (f" (obs_history={t}: build the data with obs_history={t}, as run_training does)"
                if any(k.startswith("history_") for k in missing) else "")
        raise ValueError(f"batch lacks {missing} (has {sorted(batch)}){hint}")
    hw = c.image_hw or (None, None)
    check_shape("images", batch["images"], (None, c.n_cameras, 3, *hw),
                f"(B, n_cameras={c.n_cameras}, 3, H, W) with (H, W) = image_hw={c.image_hw}")
    if batch["images"].dtype != torch.uint8:
        raise ValueError(f"batch['images'] must be uint8, got {batch['images'].dtype}")
    b = batch["images"].shape[0]
    check_shape("qpos", batch["qpos"], (b, c.qpos_dim), f"(B, qpos_dim={c.qpos_dim})")
    check_shape("actions", batch["actions"], (b, c.chunk_size, c.action_dim),
                f"(B, chunk_size={c.chunk_size}, action_dim={c.action_dim})")
    check_shape("action_pad", batch["action_pad"], (b, c.chunk_size), f"(B, chunk_size={c.chunk_size})")
    if needs_lang:
        check_shape("lang", batch["lang"], (b, c.lang_dim), f"(B, lang_dim={c.lang_dim})")
    if t > 1:
        check_shape("history_images", batch["history_images"], (b, t, c.n_cameras, 3, *hw),
                    f"(B, obs_history={t}, n_cameras={c.n_cameras}, 3, H, W)")
        if batch["history_images"].dtype != torch.uint8:
            raise ValueError(f"batch['history_images'] must be uint8, got {batch['history_images'].dtype}")
        check_shape("history_qpos", batch["history_qpos"], (b, t, c.qpos_dim), f"(B, obs_history={t}, qpos_dim)")
        check_shape("history_pad", batch["history_pad"], (b, t), f"(B, obs_history={t})")


__all__ = [
    "ACTIONS",
    "ACTION_PAD",
    "HISTORY_IMAGES",
    "HISTORY_PAD",
    "HISTORY_QPOS",
    "IMAGES",
    "LANG",
    "NORM_STATS_KEYS",
    "Normalizer",
    "OBS_LANG",
    "Policy",
    "QPOS",
    "TASK_INDEX",
    "check_shape",
    "config_from_dict",
    "config_to_dict",
    "stack_observation",
    "validate_norm_stats",
]
