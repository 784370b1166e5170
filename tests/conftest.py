"""Shared test setup: headless rendering, one thread per test process, reference files."""

import functools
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


@functools.cache
def committed_results_gap() -> str:
    """Why the committed ``results/`` are not a generation of the current pipeline ('' if they are): an
    executed notebook copy (``results/notebooks/``) or an evaluation of params.yaml's ``evals`` missing.
    Between a change of the pipeline's layout and the default study's re-run they are an earlier one."""
    import yaml

    stages = yaml.safe_load((REPO / "dvc.yaml").read_text())["stages"]
    notebooks = [o for st in stages.values() if isinstance(st, dict) for o in st.get("outs") or []
                 if isinstance(o, str) and o.startswith("results/notebooks/")]
    missing = [o for o in notebooks if not (REPO / o).is_file()]
    evals = yaml.safe_load((REPO / "params.yaml").read_text()).get("evals") or {}
    missing += [f"results/evaluation/{e}" for e in evals
                if not (REPO / "results" / "evaluation" / e / "episodes.csv").is_file()]
    if not missing:
        return ""
    return (f"the committed results are an earlier generation (missing: {', '.join(missing[:4])}"
            f"{' ...' if len(missing) > 4 else ''}); the default study's re-run writes them")


def pytest_runtest_setup(item):
    """Tests marked ``committed_results`` check the committed results of the current pipeline: they are
    skipped, saying why, while ``results/`` holds an earlier generation (see ``committed_results_gap``).

    Under xdist, a worker running any other test lowers its priority (once: niceness only rises),
    so the smoke pipeline, the suite's longest path, gets the CPU when both want it."""
    if item.get_closest_marker("committed_results") and (gap := committed_results_gap()):
        pytest.skip(gap)
    if os.environ.get("PYTEST_XDIST_WORKER") and item.path.name != FIRST[0] and os.nice(0) < 10:
        os.nice(10 - os.nice(0))
