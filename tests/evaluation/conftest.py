"""Tiny evaluation settings: small images, short horizons, a few episodes (the cores are shared)."""

from __future__ import annotations

import sys
import zlib
from pathlib import Path

import numpy as np
import pytest
import torch

from roboagent_study.constants import LANG_DIM
from roboagent_study.evaluation.config import EvalConfig
from roboagent_study.evaluation.results import OUTCOME_COLUMNS

torch.set_num_threads(1)
sys.path.insert(0, str(Path(__file__).parent))  # eval_testing, for this process and spawned workers

HW = (48, 84)
#: Tasks the scripted expert solves reliably (the experts are still being tuned).
RELIABLE = ("slide_open_drawer", "plunge_toaster")


@pytest.fixture
def tiny_config():
    def make(**overrides):
        params = dict(levels=("L1",), episodes=2, tasks=RELIABLE, image_size=HW, horizon=6, workers=1,
                      videos_per_level=0)
        params.update(overrides)
        return EvalConfig(**params)

    return make


def fake_embeddings(sentences) -> dict:
    """Deterministic unit vectors per sentence (no sentence model in the tests)."""
    out = {}
    for s in sentences:
        v = np.random.default_rng(zlib.crc32(s.encode())).normal(size=LANG_DIM).astype(np.float32)
        out[s] = v / np.linalg.norm(v)
    return out


def outcomes(rows) -> list[tuple]:
    """Rows reduced to what must be reproducible, in a fixed order."""
    return sorted(tuple(r[c] for c in OUTCOME_COLUMNS) for r in rows)
