"""What each DVC stage reads of ``params.yaml``, resolved at the current scale, one small file per stage.

DVC records a stage's ``params`` values in ``dvc.lock``, and re-reads and rewrites the whole lock file
after every stage. With every stage listing its sections and their profile overrides, the lock
held ~400 kB of repeated params and DVC spent longer on it than a smoke stage spends working. So the
``params`` stage (the only one listing params: all of ``params.yaml``, which ``dvc exp show`` and
``dvc params diff`` read) writes ``build/params/<stage>.json`` (``<stage>/<item>.json`` for a
``foreach`` stage): the sections ``STAGE_KEYS`` names for it, with the active profile merged in.
Each stage depends on its file, so it re-runs exactly when what it reads at this scale changed
(editing another scale's profile re-runs nothing). ``roboagent-study stage-params`` writes them.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .params import load_params

#: Where the ``params`` stage writes the files.
OUT = "build/params"

#: stage -> the params section whose items its ``foreach`` iterates (in params.yaml as written).
FOREACH = {"train": "runs", "train_plasticity": "plasticity_runs", "finetune": "finetune_runs",
           "eval": "evals", "search": "searches"}

_RUN = ["policies.{item[policy]}", "trainer", "training_data", "task_sets", "budgets"]

#: stage -> the dotted keys of the resolved params its command reads (``{key}`` is a foreach item's
#: name, ``{item[x]}`` a field of its value). ``scale`` is in every file.
STAGE_KEYS: dict[str, list[str]] = {
    "collect": ["seed", "collect"],
    "dataset_report": ["dataset_report"],
    "augment": ["augment"],
    "augmentation_report": ["collect.image_size", "augment"],
    "collect_plasticity": ["seed", "collect", "plasticity.collect"],
    "augment_plasticity": ["augment", "plasticity.augment"],
    "train": ["runs.{key}", *_RUN],
    "train_plasticity": ["plasticity_runs.{key}", *_RUN],
    "finetune": ["finetune_runs.{key}", *_RUN],
    "eval": ["evals.{key}", "evaluation", "task_sets"],
    "search": ["searches.{key}", "runs.{item[run]}", "policies", "trainer", "training_data", "task_sets",
               "budgets"],
    "audit": ["audit", "task_sets"],
    "training_report": ["report", "policies", "trainer", "runs", "training_data", "task_sets", "budgets",
                        "plasticity_runs", "finetune_runs", "evals"],
    "evaluation_report": ["report", "audit.out"],
    "ablations_report": ["report"],
    "plasticity_report": ["report"],
    "report": ["report", "policies", "trainer", "runs", "training_data", "task_sets", "collect.out", "augment",
               "audit.out", "plasticity", "budgets", "plasticity_runs", "finetune_runs", "evals"],
}


def _get(tree: Mapping[str, Any], dotted: str) -> Any:
    node: Any = tree
    for part in dotted.split("."):
        if not isinstance(node, Mapping) or part not in node:
            raise KeyError(f"params.yaml has no {dotted!r} (missing {part!r})")
        node = node[part]
    return node


def stage_files(raw: Mapping[str, Any], params: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Relative file path -> its content, for every stage of ``STAGE_KEYS``. ``raw``: params.yaml as
    written (what DVC's ``foreach`` iterates); ``params``: resolved at the scale (``load_params``)."""
    files = {}
    for stage, keys in STAGE_KEYS.items():
        if stage not in FOREACH:
            files[f"{stage}.json"] = {"scale": params["scale"], **{k: _get(params, k) for k in keys}}
            continue
        for key, item in (raw.get(FOREACH[stage]) or {}).items():
            dotted = [k.format(key=key, item=item or {}) for k in keys]
            files[f"{stage}/{key}.json"] = {"scale": params["scale"], **{k: _get(params, k) for k in dotted}}
    return files


def stage_file(stage: str, key: str | None = None, out: str | Path = OUT) -> Path:
    """The file of ``stage`` (``train`` and ``key`` ``mt_act``: ``build/params/train/mt_act.json``)."""
    if stage not in STAGE_KEYS:
        raise KeyError(f"no stage {stage!r} in stage_params.STAGE_KEYS; stages: {sorted(STAGE_KEYS)}")
    if (key is None) != (stage not in FOREACH):
        raise ValueError(f"stage {stage!r} {'needs' if stage in FOREACH else 'takes no'} a foreach key")
    return Path(out) / (f"{stage}/{key}.json" if key is not None else f"{stage}.json")


def write_stage_files(params_file: str | Path = "params.yaml", out: str | Path = OUT) -> dict[str, list[str]]:
    """Write every stage's file under ``out``; a file whose content is unchanged is not touched, one no
    stage has any more is removed. Returns {"written": [...], "unchanged": [...], "removed": [...]}."""
    import yaml

    from .evaluation.results import write_text_atomic

    raw = yaml.safe_load(Path(params_file).read_text()) or {}
    files = stage_files(raw, load_params(params_file))
    out = Path(out)
    report: dict[str, list[str]] = {"written": [], "unchanged": [], "removed": []}
    for rel, content in sorted(files.items()):
        path = out / rel
        text = json.dumps(content, indent=1, sort_keys=True, default=str) + "\n"
        if path.is_file() and path.read_text() == text:
            report["unchanged"].append(rel)
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(path, text)
        report["written"].append(rel)
    for path in sorted(out.rglob("*.json")) if out.is_dir() else []:
        rel = path.relative_to(out).as_posix()
        if rel not in files:
            path.unlink()
            report["removed"].append(rel)
    return report


def _run(args: argparse.Namespace) -> int:
    done = write_stage_files(args.params, args.out)
    print(f"{args.out}: {len(done['written'])} written, {len(done['unchanged'])} unchanged, "
          f"{len(done['removed'])} removed")
    return 0


def add_commands(sub) -> None:
    p = sub.add_parser("stage-params", help="write what each DVC stage reads of params.yaml, resolved",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("--params", default="params.yaml", help="the params file (default: params.yaml)")
    p.add_argument("--out", default=OUT, help=f"folder of the stage files (default: {OUT})")
    p.set_defaults(handler=_run)
