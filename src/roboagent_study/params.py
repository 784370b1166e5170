"""``params.yaml``: one file, three scales one switch apart (``scale: smoke | default | paper``).

The top-level sections hold the default (CPU) study; ``profiles.<scale>`` overrides sizes for the
other scales. Every stage reads ``load_params()``, which merges the active profile over the base
sections, so ``dvc exp run -S scale=smoke`` or ``-S mt_act.chunk_size=40`` work unchanged.
"""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import Any

import yaml

SCALES = ("smoke", "default", "paper")
PARAMS_FILE = "params.yaml"


def deep_merge(base: dict, override: dict) -> dict:
    """``base`` with ``override`` merged in (dicts recursively, everything else replaced)."""
    out = copy.deepcopy(base)
    for k, v in (override or {}).items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def find_params_file(start: str | os.PathLike | None = None) -> Path:
    here = Path(start or os.getcwd()).resolve()
    for d in (here, *here.parents):
        if (d / PARAMS_FILE).exists():
            return d / PARAMS_FILE
    raise FileNotFoundError(f"no {PARAMS_FILE} in {here} or any folder above it")


def load_params(path: str | os.PathLike | None = None, scale: str | None = None) -> dict[str, Any]:
    """The effective parameters: base sections with ``profiles[scale]`` merged over them."""
    path = Path(path) if path else find_params_file()
    raw = yaml.safe_load(Path(path).read_text()) or {}
    scale = scale or os.environ.get("ROBOAGENT_SCALE") or raw.get("scale", "default")
    if scale not in SCALES:
        raise ValueError(f"unknown scale {scale!r} in {path}; valid scales: {SCALES}")
    profiles = raw.pop("profiles", {}) or {}
    unknown = sorted(set(profiles) - set(SCALES))
    if unknown:
        raise ValueError(f"unknown profile(s) {unknown} in {path}; valid: {SCALES}")
    params = deep_merge(raw, profiles.get(scale, {}))
    params["scale"] = scale
    return params
