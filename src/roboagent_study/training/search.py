"""A grid search by validation loss, as the paper chose its RT-1 and BeT hyper-parameters.

The paper's appendix: discrete action sizes 64 / 256 / 512 (RT-1's bins, BeT's clusters),
learning rates 1e-3 / 1e-4 and AdamW weight decays 1e-2 / 1e-3 / 1e-4, "the hyper-parameters
with lowest validation loss" kept (``PAPER_GRIDS``, checked against ``paper_numbers.yaml``).

A grid maps dotted keys of a training config (``policy.<param>``, ``trainer.<option>``,
``data.<option>``) to the values to try; every combination is one run of ``run_training`` in
its own folder under ``run_root`` with the same trainer budget::

    result = grid_search(config, PAPER_GRIDS["rt1"], "runs/search_rt1", data_dir="data/roboset_sim")
    result.best  # {"policy.n_bins": 256, "trainer.lr": 1e-4, ..., "val_loss": 2.31, "run_dir": ...}

Datasets are built once per distinct data section (runs usually share them). Runs resume: a
search that was interrupted continues where it stopped and finished runs are not trained
again. ``search.csv`` in ``run_root`` holds one row per run (written after every run).

Note that validation losses of different action sizes are not on one scale (a cross-entropy
over 512 bins starts higher than over 64); the paper compared them all the same, and so does
this helper.
"""

from __future__ import annotations

import copy
import csv
import itertools
import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

SEARCH_TABLE = "search.csv"
SECTIONS = ("policy", "trainer", "data")

_SHARED = {"trainer.lr": [1.0e-3, 1.0e-4], "trainer.weight_decay": [1.0e-2, 1.0e-3, 1.0e-4]}
#: The paper's search per baseline (appendix "Hyper-parameters for MT-ACT and baselines").
PAPER_GRIDS: dict[str, dict[str, list[Any]]] = {
    "rt1": {"policy.n_bins": [64, 256, 512], **_SHARED},
    "bet": {"policy.n_clusters": [64, 256, 512], **_SHARED},
}


@dataclass
class SearchResult:
    """rows: one dict per run, in grid order (the point's keys, ``val_loss``, ``run``,
    ``run_dir``, ``global_step``, ``stop_reason``, ``wall_s``); best: the row with the lowest
    ``val_loss``; table: the CSV file the rows were written to."""

    rows: list[dict[str, Any]]
    best: dict[str, Any]
    table: Path


def grid_points(grid: Mapping[str, Sequence[Any]]) -> list[dict[str, Any]]:
    """Every combination of the grid's values, the first key varying slowest."""
    if not grid:
        raise ValueError("the grid is empty")
    for key, values in grid.items():
        section = key.split(".", 1)[0]
        if section not in SECTIONS or "." not in key:
            raise ValueError(f"grid key {key!r} must be '<section>.<name>' with section one of {list(SECTIONS)}")
        if isinstance(values, (str, bytes)) or not isinstance(values, Sequence) or not values:
            raise ValueError(f"grid key {key!r} needs a non-empty list of values, got {values!r}")
    keys = list(grid)
    return [dict(zip(keys, combo)) for combo in itertools.product(*(grid[k] for k in keys))]


def apply_point(config: Mapping[str, Any], point: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of the training ``config`` with the point's dotted keys set."""
    out = copy.deepcopy(dict(config))
    for key, value in point.items():
        section, name = key.split(".", 1)
        if section == "policy":
            policy = out.setdefault("policy", {})
            policy.setdefault("params", {})
            target = policy["params"] = dict(policy["params"] or {})
        else:
            target = out[section] = dict(out.get(section) or {})
        target[name] = value
    return out


def run_name(index: int, point: Mapping[str, Any]) -> str:
    """Folder name of a run: its grid index and values, e.g. ``03_n_bins-256_lr-0.0001``."""
    parts = [f"{k.split('.', 1)[1]}-{v}" for k, v in point.items()]
    name = f"{index:02d}_" + "_".join(parts)
    return "".join(ch if ch.isalnum() or ch in "-_." else "-" for ch in name)


def grid_search(
    config: Mapping[str, Any],
    grid: Mapping[str, Sequence[Any]],
    run_root: str | os.PathLike,
    data_dir: str | os.PathLike | None = None,
    dataset_kwargs: Mapping[str, Any] | None = None,
) -> SearchResult:
    """Train ``config`` (policy / trainer / data sections, as for ``run_training``) once per
    grid point under ``run_root`` and pick the run with the lowest validation loss.

    The trainer's budget (``epochs`` / ``max_steps`` / ``time_budget_min``) is the config's:
    set a small one. Every run needs a validation split (``val_loss`` is the trainer's best).
    """
    from roboagent_study.policies.registry import make_config
    from roboagent_study.training.datasets import build_datasets
    from roboagent_study.training.train import _split_config, run_training

    points = grid_points(grid)
    configs = [apply_point(config, p) for p in points]
    prepared = []
    for cfg in configs:  # every config is checked before anything trains
        name, params, _, data = _split_config(cfg)
        policy_config = make_config(name, params)
        prepared.append((data, policy_config.chunk_size, getattr(policy_config, "obs_history", 1)))

    root = Path(run_root)
    root.mkdir(parents=True, exist_ok=True)
    bundles: dict[str, Any] = {}
    rows: list[dict[str, Any]] = []
    for i, (point, cfg, (data, chunk, history)) in enumerate(zip(points, configs, prepared)):
        key = json.dumps([data, chunk, history], sort_keys=True, default=str)
        if key not in bundles:
            bundles[key] = build_datasets(data, data_dir, chunk_size=chunk, dataset_kwargs=dataset_kwargs,
                                          obs_history=history)
            if bundles[key].val is None:
                raise ValueError("a search by validation loss needs a validation split (val_fraction > 0)")
        name = run_name(i, point)
        result = run_training(cfg, data_dir, root / name, resume=True, bundle=bundles[key])
        rows.append({**point, "val_loss": result.best_metric, "run": name, "run_dir": str(result.run_dir),
                     "global_step": result.global_step, "stop_reason": result.stop_reason,
                     "wall_s": round(result.wall_s, 3)})
        _write_table(root / SEARCH_TABLE, rows)
    best = min(rows, key=lambda r: float("inf") if r["val_loss"] is None else r["val_loss"])
    return SearchResult(rows=rows, best=best, table=root / SEARCH_TABLE)


def _write_table(path: Path, rows: list[dict[str, Any]]) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)


def search_config_from_params(
    params: Mapping[str, Any], name: str
) -> tuple[dict[str, Any], dict[str, list[Any]], dict[str, Any]]:
    """The base training config, the grid and the run's own point of search ``name`` of
    params.yaml's ``searches`` (``used``: the values the study's run gives the grid's keys).

    ``searches.<name>``: ``run`` (a run of ``runs``, default ``name``) whose config is the base;
    ``params`` / ``trainer`` / ``data`` merged over that run's sections (a short fixed budget,
    a task subset: ``data.tasks`` may name ``task_sets`` entries, ``[$name]``); ``grid``: ``paper`` (the
    paper's grid for the run's policy, ``PAPER_GRIDS``) or a mapping of dotted keys to values.
    """
    from roboagent_study.params import deep_merge, expand_task_sets
    from roboagent_study.training.train import config_from_params

    searches = dict(params.get("searches") or {})
    if name not in searches:
        raise ValueError(f"unknown search {name!r}; searches in params.yaml: {sorted(searches)}")
    spec = dict(searches[name] or {})
    run_config = config_from_params(params, spec.get("run", name))
    config = copy.deepcopy(run_config)
    config["policy"]["params"] = deep_merge(config["policy"]["params"], spec.get("params") or {})
    config["trainer"] = deep_merge(config["trainer"], spec.get("trainer") or {})
    data = deep_merge(config["data"], spec.get("data") or {})
    if data.get("tasks") is not None:
        data["tasks"] = expand_task_sets(data["tasks"], params.get("task_sets"), where=f"searches.{name}.data.tasks")
    config["data"] = data
    grid = spec.get("grid", "paper")
    if grid == "paper":
        policy = config["policy"]["name"]
        if policy not in PAPER_GRIDS:
            raise ValueError(f"search {name!r}: the paper searched {sorted(PAPER_GRIDS)} only, not {policy!r}; "
                             "give the search a grid of dotted keys")
        grid = PAPER_GRIDS[policy]
    elif not isinstance(grid, Mapping):
        raise ValueError(f"search {name!r}: grid must be 'paper' or a mapping of dotted keys to lists, got {grid!r}")
    grid = {k: list(v) for k, v in dict(grid).items()}
    return config, grid, point_of(run_config, list(grid))


def point_of(config: Mapping[str, Any], keys: Sequence[str]) -> dict[str, Any]:
    """The values a training ``config`` gives the grid's dotted ``keys`` (None where unset)."""
    out = {}
    for key in keys:
        section, name = key.split(".", 1)
        node = dict(config.get(section) or {})
        if section == "policy":
            node = dict(node.get("params") or {})
        out[key] = node.get(name)
    return out


def search_summary(name: str, config: Mapping[str, Any], grid: Mapping[str, Sequence[Any]],
                   result: SearchResult, used: Mapping[str, Any]) -> dict[str, Any]:
    """What a search chose beside what the study's run uses: ``best`` (the grid point with the
    lowest validation loss), ``used`` (the run's own values of the grid's keys) and whether
    they agree, with the validation loss of the used point where the grid holds it."""
    keys = list(grid)
    best = {k: result.best[k] for k in keys}
    used = {k: used.get(k) for k in keys}
    used_row = next((r for r in result.rows if all(r[k] == used[k] for k in keys)), None)
    return {
        "search": name, "policy": config["policy"]["name"], "grid": {k: list(v) for k, v in grid.items()},
        "points": len(result.rows), "best": best, "best_val_loss": result.best["val_loss"],
        "used": used, "used_val_loss": None if used_row is None else used_row["val_loss"],
        "used_is_best": best == used,
        "trainer": {k: config["trainer"].get(k) for k in ("max_steps", "time_budget_min", "batch_size")},
        "tasks": config["data"].get("tasks"),
    }


#: What a grid point's row holds that is not a function of the search's inputs (kept out of
#: ``<name>.csv``): its folder on this machine, its wall time (``timings/search_<name>.json``).
_NOT_RESULTS = ("run_dir", "wall_s")


def write_search_outputs(out_dir: str | os.PathLike, name: str, result: SearchResult,
                         summary: Mapping[str, Any], timings_out: str | os.PathLike | None = None
                         ) -> tuple[Path, Path]:
    """``<out_dir>/<name>.csv`` (one row per grid point) and ``<name>.json`` (the summary), each
    written to a temporary file and renamed; both are functions of the search's inputs (the
    report stages depend on them). The runs' wall times go to ``timings_out`` (default
    ``<out_dir>/../timings/search_<name>.json``: ``wall_s``, the total, and ``points``, run ->
    seconds), which no stage depends on."""
    from roboagent_study.data.files import timings_path, write_json_atomic

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    table = out / f"{name}.csv"
    _write_table(table, [{k: v for k, v in r.items() if k not in _NOT_RESULTS} for r in result.rows])
    path = write_json_atomic(out / f"{name}.json", json.loads(json.dumps(summary, default=str)))
    walls = {r["run"]: r.get("wall_s") for r in result.rows}
    write_json_atomic(timings_path(f"search_{name}", out.parent) if timings_out is None else timings_out,
                      {"search": name, "points": walls,
                       "wall_s": sum(w for w in walls.values() if w is not None)})
    return table, path
