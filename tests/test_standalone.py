"""The study stands alone: its reference facts are inside the repository, and nothing reads
a folder beside it (a user's clone has nothing beside it)."""

import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

from roboagent_study import reference

REPO = Path(__file__).resolve().parents[1]
REFERENCE_FILES = ("paper_numbers.yaml", "released_text_embeddings.json", "tasks.md", "README.md")
# Sources that code, tests and stages read; a path that climbs out of the repository is a defect.
SOURCE_GLOBS = ("src/**/*.py", "tests/**/*.py", "notebooks/*.py", "dvc.yaml", "params.yaml", "Makefile",
                "pyproject.toml")
OUTSIDE = ("../" + "shared", "shared/" + "reference")  # split so this file does not match itself


def test_reference_facts_are_tracked_in_the_repository():
    if not (REPO / ".git").exists():
        pytest.skip("not a git checkout")
    tracked = set(subprocess.run(["git", "ls-files", "reference"], cwd=REPO, capture_output=True, text=True,
                                 check=True).stdout.split())
    missing = [f for f in REFERENCE_FILES if f"reference/{f}" not in tracked]
    assert not missing, f"reference files not in git (a clone would lack them): {missing}"


def test_reference_dir_is_the_repositorys_own(monkeypatch):
    monkeypatch.delenv(reference.ENV_VAR, raising=False)
    monkeypatch.chdir(REPO)
    assert reference.reference_dir().resolve() == REPO / "reference"
    numbers = reference.paper_numbers()
    assert numbers["hyperparameters"]["mt_act"]["epochs"] == 2000 and len(numbers["claims"]) >= 10
    released = reference.released_embeddings()
    assert len(released["instructions"]) == 38 and len(released["embeddings"][0]) == 384


def test_reference_dir_outside_any_repository_falls_back_to_the_package_source(tmp_path, monkeypatch):
    monkeypatch.delenv(reference.ENV_VAR, raising=False)
    monkeypatch.chdir(tmp_path)  # no params.yaml here or above
    assert reference.reference_dir() == reference.SOURCE_REPO / "reference"


def test_reference_dir_follows_the_repository_being_run(tmp_path, monkeypatch):
    """A DVC stage runs at the root of its repository: that repository's facts are the ones read."""
    monkeypatch.delenv(reference.ENV_VAR, raising=False)
    (tmp_path / "params.yaml").write_text("scale: smoke\n")
    shutil.copytree(REPO / "reference", tmp_path / "reference")
    (tmp_path / "sub").mkdir()
    monkeypatch.chdir(tmp_path / "sub")
    assert reference.reference_dir() == tmp_path / "reference"


def test_override_is_checked(tmp_path, monkeypatch):
    monkeypatch.setenv(reference.ENV_VAR, str(tmp_path))
    with pytest.raises(FileNotFoundError, match=str(tmp_path)):
        reference.reference_dir()
    (tmp_path / "paper_numbers.yaml").write_text(yaml.safe_dump({"claims": []}))
    assert reference.paper_numbers() == {"claims": []}


def test_nothing_reads_a_folder_beside_the_repository():
    offenders = []
    for pattern in SOURCE_GLOBS:
        for path in REPO.glob(pattern):
            text = path.read_text(errors="replace")
            offenders += [f"{path.relative_to(REPO)}: {o!r}" for o in OUTSIDE if o in text]
    assert not offenders, offenders
