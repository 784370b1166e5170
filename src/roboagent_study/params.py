"""``params.yaml``: one file, three scales one switch apart (``scale: smoke | default | paper``).

The top-level sections hold the default (CPU) study; ``profiles.<scale>`` overrides sizes for the
other scales. Every stage reads ``load_params()``, which merges the active profile over the base
sections, so ``dvc exp run -S scale=smoke`` or ``-S policies.mt_act.chunk_size=40`` work unchanged.
``$ROBOAGENT_SCALE`` picks the scale of a command run by hand; a DVC stage refuses it when it
differs from params.yaml's (DVC would record one scale and the stage run another).
"""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import Any

import yaml

SCALES = ("smoke", "default", "paper")
PARAMS_FILE = "params.yaml"
SCALE_ENV = "ROBOAGENT_SCALE"


def _unshared(node: Any) -> Any:
    """``node`` rebuilt with a fresh dict / list at every level: YAML aliases (``*abl``, ``<<: *abl``)
    load as one object shared by every place that names it, so editing one run would edit them all."""
    if isinstance(node, dict):
        return {k: _unshared(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_unshared(v) for v in node]
    return node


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


def _env_scale(recorded: str, path: Path) -> str | None:
    """``$ROBOAGENT_SCALE``, for commands run by hand. DVC sees only params.yaml, so inside a DVC
    stage (``$DVC_STAGE`` set) a scale other than the recorded one is refused, not used."""
    env = os.environ.get(SCALE_ENV) or None
    stage = os.environ.get("DVC_STAGE")
    if env and stage and env != recorded:
        raise ValueError(f"${SCALE_ENV}={env!r}, but {path} records scale {recorded!r} and DVC stage {stage!r} "
                         f"tracks only params.yaml; unset {SCALE_ENV}, or run `dvc exp run -S scale={env}`")
    return env


def load_params(path: str | os.PathLike | None = None, scale: str | None = None) -> dict[str, Any]:
    """The effective parameters: base sections with ``profiles[scale]`` merged over them.

    ``scale``: explicit, else ``$ROBOAGENT_SCALE`` (see :func:`_env_scale`), else params.yaml's."""
    path = Path(path) if path else find_params_file()
    raw = _unshared(yaml.safe_load(Path(path).read_text()) or {})
    scale = scale or _env_scale(raw.get("scale", "default"), path) or raw.get("scale", "default")
    if scale not in SCALES:
        raise ValueError(f"unknown scale {scale!r} in {path}; valid scales: {SCALES}")
    profiles = raw.pop("profiles", {}) or {}
    unknown = sorted(set(profiles) - set(SCALES))
    if unknown:
        raise ValueError(f"unknown profile(s) {unknown} in {path}; valid: {SCALES}")
    params = deep_merge(raw, profiles.get(scale, {}))
    params["scale"] = scale
    return params


def expand_task_sets(value: Any, task_sets: dict[str, Any] | None) -> Any:
    """``value`` with ``$name`` references to ``params["task_sets"]`` replaced by their lists.

    A string ``"$name"`` becomes the list; a list has each ``"$name"`` entry spliced in place;
    anything else is returned as it is. An unknown name raises a ValueError listing the sets.
    """
    sets = dict(task_sets or {})

    def lookup(name: str) -> list:
        if name[1:] not in sets:
            raise ValueError(f"unknown task set {name!r}; task_sets in params.yaml: {sorted(sets)}")
        return list(sets[name[1:]])

    if isinstance(value, str) and value.startswith("$"):
        return lookup(value)
    if isinstance(value, (list, tuple)):
        out: list = []
        for v in value:
            out += lookup(v) if isinstance(v, str) and v.startswith("$") else [v]
        return out
    return value


def section_over(params: dict[str, Any], base: str, dotted: str | None) -> dict[str, Any]:
    """Section ``base`` of ``params`` with the section at dotted path ``dotted`` (e.g.
    ``plasticity.collect``) merged over it; ``dotted`` None or equal to ``base``: ``base`` alone."""
    out = dict(params.get(base) or {})
    if not dotted or dotted == base:
        return out
    node: Any = params
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            raise ValueError(f"params have no section {dotted!r} (missing {part!r})")
        node = node[part]
    if not isinstance(node, dict):
        raise ValueError(f"params section {dotted!r} is not a mapping: {node!r}")
    return deep_merge(out, node)
