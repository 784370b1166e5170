"""Shared test setup: headless rendering, one thread per test process, reference files."""

import json
import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
os.environ.setdefault("HF_HUB_OFFLINE", "1")

REPO = Path(__file__).resolve().parents[1]
REFERENCE = REPO.parent / "shared" / "reference"


@pytest.fixture(scope="session")
def released_sentences() -> set[str]:
    path = REFERENCE / "released_text_embeddings.json"
    if not path.exists():
        pytest.skip(f"reference file {path} is absent")
    data = json.loads(path.read_text())
    return {(d["text"] if isinstance(d, dict) else d).strip() for d in data["instructions"]}
