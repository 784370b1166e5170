"""The same inputs regenerate the same outputs, byte for byte: a small `collect`, an `augment` of
it and the dataset notebook, each run twice into separate folders and compared file by file.

The executed notebook (``build/notebooks/*.ipynb``) is left out: papermill records when each cell
ran in it, and no stage depends on it. So are the timing files (``--timings``), which hold the
wall times on purpose, outside the data.
"""

import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
TASKS = ["pick_butter_drawer", "flap_open_oven"]   # the dataset notebook's sample tasks: it draws both


def _files(root: Path) -> dict[str, bytes]:
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def assert_same_files(a: Path, b: Path) -> dict[str, bytes]:
    fa, fb = _files(a), _files(b)
    assert sorted(fa) == sorted(fb), f"different files: {sorted(set(fa) ^ set(fb))}"
    differ = [name for name in fa if fa[name] != fb[name]]
    assert not differ, f"files that differ between two runs on the same inputs: {differ}"
    return fa


def _study(root: Path, workers: int) -> Path:
    """One fresh copy of the study's inputs at ``root``, its data collected, augmented and reported."""
    from roboagent_study.augment.config import AugmentConfig
    from roboagent_study.augment.runner import augment_dataset
    from roboagent_study.data.collect import CollectConfig, collect
    from roboagent_study.notebooks import run_notebook

    shutil.copytree(REPO / "notebooks", root / "notebooks", ignore=shutil.ignore_patterns("lab"))
    shutil.copy(REPO / "params.yaml", root / "params.yaml")
    data = root / "data" / "roboset_sim"      # the params' collect.out, relative to the study's root
    collect(CollectConfig(out=str(data), tasks=TASKS, demos_per_task=1, scenes=[1], image_size=(16, 24),
                          depth=True, workers=workers), progress=False, timings=root / "timings" / "collect.json")
    augment_dataset(data, root / "data" / "augmented", AugmentConfig(n=1, workers=1), progress=False,
                    log=root / "timings" / "augment.json")
    run_notebook("01_dataset", {"params_file": "params.yaml"}, notebooks_dir=str(root / "notebooks"),
                 out_dir=str(root / "build" / "notebooks"))
    return root


@pytest.mark.slow  # two small collections, augmentations and dataset notebooks (about a minute)
def test_collect_augment_and_the_dataset_notebook_regenerate_the_same_bytes(tmp_path, monkeypatch):
    monkeypatch.delenv("ROBOAGENT_SCALE", raising=False)
    roots = []
    for name, workers in (("a", 1), ("b", 2)):   # the worker count is not an input of the data either
        root = tmp_path / name
        root.mkdir()
        monkeypatch.chdir(root)
        roots.append(_study(root, workers))
    a, b = roots

    data = assert_same_files(a / "data" / "roboset_sim", b / "data" / "roboset_sim")
    assert sum(name.endswith(".h5") for name in data) == 2 and "collect_summary.json" in data
    augmented = assert_same_files(a / "data" / "augmented", b / "data" / "augmented")
    assert sum(name.endswith(".h5") for name in augmented) == 2 and "augment_settings.json" in augmented
    report = assert_same_files(a / "results" / "dataset", b / "results" / "dataset")
    assert {"skill_distribution.pdf", "sample_pick_butter_drawer.pdf", "sample_flap_open_oven.png"} <= set(report)
    # the times went to the timing files, and they did differ: the comparison above is not vacuous
    assert (a / "timings" / "collect.json").read_bytes() != (b / "timings" / "collect.json").read_bytes()
