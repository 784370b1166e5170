"""`dvc exp run -S key=value` edits exactly the key it names in params.yaml.

params.yaml writes recipes once with YAML anchors and merge keys. DVC applies ``-S`` by loading
the file, setting the value and writing every value back into the round-trip tree; a mapping
shared through an alias would then take the last run's value and the edit would be lost (or
spread to every run sharing it). This runs DVC's own writer on keys inside every merged recipe.
"""

import shutil
from pathlib import Path

import pytest
import yaml

from roboagent_study.params import _unshared

PARAMS = Path(__file__).resolve().parents[1] / "params.yaml"

#: A key inside each anchored recipe, and keys of runs / evals that merge it.
EDITS = [
    "runs.abl_base.trainer.lr=1.0e-3", "runs.abl_film_off.trainer.lr=1.0e-3", "runs.abl_aug1.trainer.lr=7.0e-4",
    "runs.abl_base.data.tasks=[cap_jar]", "runs.abl_chunk40.params.chunk_size=30", "runs.abl_aug0.budget=main",
    "evals.mt_act_budget.tasks_by_level.L2=[cap_jar]", "evals.vil.tasks_by_level.L2=[cap_jar]",
    "evals.abl_film_off.levels=[L2]", "evals.abl_base.episodes=2",
    "profiles.paper.runs.vil.trainer.lr=1.0e-3", "profiles.paper.runs.cacti.trainer.lr=1.0e-3",
    "profiles.paper.runs.abl_aug1.trainer.batch_size=4", "profiles.paper.runs.bet.trainer.lr=1.0e-3",
]


def _leaves(node, prefix=""):
    if isinstance(node, dict):
        out = {}
        for k, v in node.items():
            out.update(_leaves(v, f"{prefix}{k}."))
        return out or {prefix[:-1]: {}}
    return {prefix[:-1]: node}


@pytest.mark.parametrize("edit", EDITS)
def test_set_param_edits_only_the_named_key(edit, tmp_path):
    from dvc.utils.hydra import apply_overrides

    path = tmp_path / "params.yaml"
    shutil.copy(PARAMS, path)
    apply_overrides(path, [edit])
    before = _leaves(_unshared(yaml.safe_load(PARAMS.read_text())))
    after = _leaves(_unshared(yaml.safe_load(path.read_text())))
    changed = sorted(k for k in set(before) | set(after) if before.get(k) != after.get(k))
    key = edit.split("=")[0]
    assert changed == [key], f"-S {edit} changed {changed}"
