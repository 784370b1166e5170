"""Golden test: loss, gradient statistics and inference output of a seeded tiny MT-ACT.

On failure after a deliberate model change, regenerate with
``python tests/policies/golden/make_golden.py`` and commit the new JSON with the change.
"""

import importlib.util
import json
from pathlib import Path

import pytest

GOLDEN_DIR = Path(__file__).with_name("golden")


def _make_golden_module():
    spec = importlib.util.spec_from_file_location("mt_act_make_golden", GOLDEN_DIR / "make_golden.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _compare(got, want, path=""):
    if isinstance(want, dict):
        assert set(got) == set(want), path
        for k in want:
            _compare(got[k], want[k], f"{path}.{k}")
    elif isinstance(want, list):
        assert len(got) == len(want), path
        for i, (g, w) in enumerate(zip(got, want)):
            _compare(g, w, f"{path}[{i}]")
    elif isinstance(want, float):
        # loose enough for another CPU's float summation order, tight enough for any real change
        assert got == pytest.approx(want, rel=1e-3, abs=1e-5), path
    else:
        assert got == want, path


def test_matches_golden_outputs():
    module = _make_golden_module()
    want = json.loads(module.GOLDEN_PATH.read_text())
    got = module.compute_golden()
    want.pop("torch_version")
    got.pop("torch_version")
    _compare(got, want)
