"""Exploring never destroys: every study notebook run by hand (``roboagent-study notebook NN``, what
``make lab`` invites) on a copy of a fresh clone (the tracked files only: no data sets, no runs, no
recorded rollouts) leaves ``git status`` clean. The notebooks that read only committed results (02-07;
02 reads the augment stage's committed log, ``results/timings/augment.json``) run to the end in their
scratch copy and say so first; the one that needs the data set (01) stops with an error naming it."""

import os
import subprocess
import sys
import tarfile
from pathlib import Path

import nbformat
import pytest

from roboagent_study import notebooks

REPO = Path(__file__).resolve().parents[1]
SRC = Path(notebooks.__file__).resolve().parents[1]
#: The notebooks that need a data set the clone lacks (the stage's own error says which).
NEED_DATA = {"01_dataset": "data/roboset_sim"}
pytestmark = pytest.mark.slow  # seven kernels on the committed results (a few minutes on 2 cores)


def _git(root: Path, *args: str) -> str:
    return subprocess.run(["git", *args], cwd=root, check=True, capture_output=True, text=True).stdout


@pytest.fixture(scope="module")
def clone(tmp_path_factory) -> Path:
    """The working tree's tracked files (as a fresh clone of this commit-to-be would hold them), committed."""
    root = tmp_path_factory.mktemp("fresh") / "repo"
    root.mkdir()
    files = [f for f in _git(REPO, "ls-files", "-z").split("\0") if f and os.path.lexists(REPO / f)]
    archive = root.parent / "tracked.tar"
    with tarfile.open(archive, "w") as tar:
        for f in files:
            tar.add(REPO / f, arcname=f, recursive=False)
    with tarfile.open(archive) as tar:
        tar.extractall(root, filter="tar")
    for args in (("init", "-q"), ("add", "-A"), ("-c", "user.name=t", "-c", "user.email=t@x", "commit", "-qm", "c")):
        _git(root, *args)
    assert not (root / "data" / "roboset_sim").exists() and not list(root.glob("results/evaluation/*/videos"))
    return root


def test_running_every_notebook_by_hand_on_a_fresh_clone_leaves_git_status_clean(clone):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")])}
    for name in ("DVC_STAGE", "ROBOAGENT_SCALE"):
        env.pop(name, None)
    names = sorted(p.stem for p in (clone / "notebooks").glob("*.py"))
    assert len(names) == 7
    committed = {p: p.read_bytes() for p in (clone / "results").rglob("*") if p.is_file()}
    failed = {}
    for name in names:
        proc = subprocess.run([sys.executable, "-m", "roboagent_study.cli", "notebook", name], cwd=clone, env=env,
                              capture_output=True, text=True, timeout=600)
        if proc.returncode:
            failed[name] = proc.stdout[-1500:] + proc.stderr[-1500:]
        status = _git(clone, "status", "--porcelain", "--untracked-files=all")
        assert status == "", f"running {name} by hand changed the clone:\n{status}"
    assert {p: p.read_bytes() for p in (clone / "results").rglob("*") if p.is_file()} == committed
    assert sorted(failed) == sorted(NEED_DATA), {k: v[-600:] for k, v in failed.items()}
    for name, why in NEED_DATA.items():
        assert why in failed[name], failed[name][-600:]
    for name in set(names) - set(NEED_DATA):
        copy = clone / notebooks.SCRATCH_DIR / name / notebooks.COMMITTED_DIR / f"{name}.ipynb"
        nb = nbformat.read(str(copy), as_version=4)
        note = nb.cells[0].outputs[0]["data"]["text/markdown"]
        assert notebooks.SCRATCH_TAG in nb.cells[0].metadata["tags"] and "A scratch run" in note, name
        assert notebooks.absolute_paths(nb) == [], name
    strip = clone / notebooks.SCRATCH_DIR / "04_evaluation" / "results" / "figures" / "rollout_strip.png"
    assert strip.is_file() and strip.read_bytes() != (clone / "results" / "figures" / "rollout_strip.png").read_bytes()
