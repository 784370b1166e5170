"""Checkpoints as plain containers: tensors, numbers, strings, lists and dicts only.

A checkpoint file is ``torch.save`` of::

    {
      "format": "roboagent_study.checkpoint", "version": 1,
      "policy_name": "mt_act",
      "policy_config": {...},         # the config dataclass as a dict
      "norm_stats": {...},            # action/qpos mean and std lists
      "state_dict": {name: tensor},
      "trainer_state": {...} | None,  # optimizer, scheduler, counters, RNG states, trainer config
    }

No class is pickled, so it loads with ``torch.load(weights_only=True)`` and old runs do not
depend on today's code paths beyond the config keys.
"""

from __future__ import annotations

import os
import random
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch

from roboagent_study.policies.base import Policy
from roboagent_study.policies.registry import make_policy

FORMAT = "roboagent_study.checkpoint"
VERSION = 1


def checkpoint_payload(policy: Policy, trainer_state: Mapping[str, Any] | None = None) -> dict:
    """The dict that ``save_checkpoint`` writes (tensors are detached CPU copies)."""
    return {
        "format": FORMAT,
        "version": VERSION,
        "policy_name": policy.name,
        "policy_config": policy.config_dict(),
        "norm_stats": {k: list(v) for k, v in policy.norm_stats.items()},
        "state_dict": {k: v.detach().cpu().clone() for k, v in policy.state_dict().items()},
        "trainer_state": None if trainer_state is None else dict(trainer_state),
    }


def save_checkpoint(path: str | os.PathLike, policy: Policy, trainer_state: Mapping | None = None) -> Path:
    """Write atomically (a temporary file renamed into place), so a kill never leaves half a file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    torch.save(checkpoint_payload(policy, trainer_state), tmp)
    os.replace(tmp, path)
    return path


#: Checkpoints a run folder is searched for, best first (the trainer's names).
RUN_CHECKPOINTS = ("best.pt", "last.pt")


def resolve_checkpoint(path: str | os.PathLike) -> Path:
    """The checkpoint file ``path`` names: the file itself, or a run folder's best / last."""
    path = Path(path)
    if path.is_file():
        return path
    if path.is_dir():
        for name in RUN_CHECKPOINTS:
            if (path / name).is_file():
                return path / name
        raise FileNotFoundError(f"run folder {path} holds no checkpoint ({' or '.join(RUN_CHECKPOINTS)})")
    raise FileNotFoundError(f"no checkpoint or run folder at {path}")


def load_checkpoint(path: str | os.PathLike, map_location: str | torch.device = "cpu") -> dict:
    """Read a checkpoint with ``weights_only=True`` and check its format."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no checkpoint at {path}")
    ckpt = torch.load(path, map_location=map_location, weights_only=True)
    if not isinstance(ckpt, dict) or ckpt.get("format") != FORMAT:
        raise ValueError(f"{path} is not a roboagent_study checkpoint")
    if ckpt.get("version") != VERSION:
        raise ValueError(f"{path} has checkpoint version {ckpt.get('version')}, this code reads {VERSION}")
    return ckpt


def weights_digest(ckpt: Mapping[str, Any]) -> str:
    """The SHA-256 of what a loaded checkpoint's policy computes with: its name, config,
    normalisation statistics and weights (not the trainer's counters or wall time, so two
    identical trainings give the same digest)."""
    import hashlib
    import json

    digest = hashlib.sha256(json.dumps([ckpt["policy_name"], ckpt["policy_config"], ckpt["norm_stats"]],
                                       sort_keys=True, default=str).encode())
    for name in sorted(ckpt["state_dict"]):
        t = ckpt["state_dict"][name].detach().cpu().contiguous()
        digest.update(f"{name}:{t.dtype}:{tuple(t.shape)}".encode())
        digest.update(t.reshape(-1).view(torch.uint8).numpy().tobytes() if t.numel() else b"")
    return digest.hexdigest()


def policy_from_checkpoint(ckpt: Mapping[str, Any], expected_name: str | None = None) -> Policy:
    """Rebuild the policy a loaded checkpoint describes and load its weights."""
    name = ckpt["policy_name"]
    if expected_name is not None and name != expected_name:
        raise ValueError(f"checkpoint holds a {name!r} policy, expected {expected_name!r}")
    policy = make_policy(name, ckpt["policy_config"], ckpt["norm_stats"])
    policy.load_state_dict(ckpt["state_dict"])
    return policy


def load_policy(
    path: str | os.PathLike, expected_name: str | None = None, map_location: str | torch.device = "cpu"
) -> Policy:
    """The policy saved at ``path``, in eval mode, ready for ``reset`` / ``act``."""
    policy = policy_from_checkpoint(load_checkpoint(path, map_location), expected_name)
    return policy.to(map_location).eval()


# --- RNG states as plain containers ------------------------------------------------------------
def capture_rng_state() -> dict[str, Any]:
    np_state = np.random.get_state()
    py_state = random.getstate()
    state = {
        "torch": torch.get_rng_state(),
        "numpy": {
            "name": np_state[0],
            "keys": torch.from_numpy(np_state[1].astype(np.int64)),
            "pos": int(np_state[2]),
            "has_gauss": int(np_state[3]),
            "cached_gaussian": float(np_state[4]),
        },
        "python": {"version": py_state[0], "state": list(py_state[1]), "gauss": py_state[2]},
    }
    if torch.cuda.is_available() and torch.cuda.is_initialized():
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def restore_rng_state(state: Mapping[str, Any]) -> None:
    torch.set_rng_state(state["torch"])
    np_s = state["numpy"]
    np.random.set_state((np_s["name"], np_s["keys"].numpy().astype(np.uint32), np_s["pos"],
                         np_s["has_gauss"], np_s["cached_gaussian"]))
    py = state["python"]
    random.setstate((py["version"], tuple(py["state"]), py["gauss"]))
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])
