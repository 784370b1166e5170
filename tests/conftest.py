"""Shared test setup: headless rendering, one thread per test process, reference files."""

import json
import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
os.environ.setdefault("HF_HUB_OFFLINE", "1")

REPO = Path(__file__).resolve().parents[1]
REFERENCE = REPO / "reference"  # the paper's facts, inside the repository (reference/README.md)


@pytest.fixture(scope="session")
def released_sentences() -> set[str]:
    data = json.loads((REFERENCE / "released_text_embeddings.json").read_text())
    return {(d["text"] if isinstance(d, dict) else d).strip() for d in data["instructions"]}


# The longest tests first: under `pytest -n 2` (make test) the smoke pipeline (about 10 minutes,
# one xdist group) starts at once on one worker while the other runs the rest of the suite.
FIRST = ("test_pipeline_smoke.py", "test_audit.py", "test_augmentation_notebook.py", "test_ddp.py")


def pytest_collection_modifyitems(config, items):
    rank = {name: i for i, name in enumerate(FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(FIRST)))  # stable: the rest keep their order


def pytest_runtest_setup(item):
    """Under xdist, a worker running any other test lowers its priority (once: niceness only rises),
    so the smoke pipeline, the suite's longest path, gets the CPU when both want it."""
    if os.environ.get("PYTEST_XDIST_WORKER") and item.path.name != FIRST[0] and os.nice(0) < 10:
        os.nice(10 - os.nice(0))
