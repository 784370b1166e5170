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


#: How a task list names a set of tasks: ``[$ablation, $L3, cap_jar]``, the one spelling everywhere.
TASK_SET_MARK = "$"


def expand_task_sets(value: Any, task_sets: dict[str, Any] | None, builtin: dict[str, Any] | None = None,
                     where: str = "tasks") -> Any:
    """``value``, a list of task names and ``$name`` references, with each reference replaced by
    the set's tasks in place (a task named twice is kept at its first place).

    Names come from ``task_sets`` (params.yaml's) and ``builtin`` (the registry's, where the
    caller knows the registry: ``sim.task_sets.builtin_task_sets``); a name in both is refused as
    ambiguous. A reference is a list entry: a bare string ``"$name"``, the old ``@name`` and an
    unknown name raise a ValueError naming the value and the known names (``where`` says which
    setting it is). A plain task name, None or anything else not a list is returned as it is.
    """
    user, builtin = dict(task_sets or {}), dict(builtin or {})
    both = sorted(set(user) & set(builtin))
    if both:
        raise ValueError(f"task_sets {both} in params.yaml reuse the name of a built-in set; rename them "
                         f"(built-in: {sorted(builtin)})")
    sets = {**user, **builtin}
    known = sorted(TASK_SET_MARK + n for n in sets)
    if isinstance(value, str):
        if value[:1] in (TASK_SET_MARK, "@"):
            raise ValueError(f"{where}: {value!r} is a string; a task set is an entry of a task list: "
                             f"write [{TASK_SET_MARK}{value[1:]}]")
        return value
    if not isinstance(value, (list, tuple)):
        return value
    out: list = []
    for entry in value:
        if isinstance(entry, str) and entry.startswith("@"):
            raise ValueError(f"{where}: {entry!r}: task sets are written {TASK_SET_MARK}name "
                             f"(write {TASK_SET_MARK}{entry[1:]}); known sets: {known}")
        if isinstance(entry, str) and entry.startswith(TASK_SET_MARK):
            name = entry[len(TASK_SET_MARK):]
            if name not in sets:
                note = "" if builtin else " (the registry's sets, e.g. $L3, are not known here: training reads " \
                                          "params.yaml's task_sets only)"
                raise ValueError(f"unknown task set {entry!r} in {where}; known sets: {known}{note}")
            out += list(sets[name])
        else:
            out.append(entry)
    return list(dict.fromkeys(out))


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
