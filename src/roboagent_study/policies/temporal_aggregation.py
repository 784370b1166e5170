"""Executing action chunks: temporal aggregation (MT-ACT / ACT) and the no-aggregation options.

A chunking policy predicts ``H`` future actions at every call. ``ActionChunkExecutor`` turns
those chunks into one action per control step, in one of three modes:

``temporal_aggregation`` (the paper)
    Predict a chunk at every step. The action executed at step t is the weighted mean of every
    prediction made for t (at most H of them), weight ``exp(-k * i)`` with ``i = 0`` the
    *oldest* prediction, so with k > 0 older predictions weigh more (ACT's choice; k = 0.01).
``open_loop``
    Predict a chunk, execute all H actions without looking, then predict again (re-plan every
    H steps). LeRobot's ACT default; it measured this above aggregation on one sim task.
``first_action``
    Predict a chunk at every step and execute only its first action (plain receding horizon).

Every tensor here has a leading env dimension N (N = 1 for a single environment).
"""

from __future__ import annotations

from collections import deque

import torch
from torch import Tensor

EXECUTION_MODES = ("temporal_aggregation", "open_loop", "first_action")


class TemporalAggregator:
    """Weighted mean of the overlapping chunk predictions for the current step.

    Call once per control step with the chunk (N, H, A) predicted at that step; returns the
    action (N, A) to execute now. Memory is the last H chunks, not the whole episode.
    """

    def __init__(self, chunk_size: int, k: float = 0.01):
        if chunk_size < 1:
            raise ValueError(f"chunk_size must be >= 1, got {chunk_size}")
        if k < 0:
            raise ValueError(f"temporal aggregation k must be >= 0, got {k}")
        self.chunk_size = chunk_size
        self.k = k
        self._chunks: deque[Tensor] = deque(maxlen=chunk_size)  # oldest first

    def reset(self) -> None:
        self._chunks.clear()

    def __call__(self, chunk: Tensor) -> Tensor:
        if chunk.ndim != 3 or chunk.shape[1] != self.chunk_size:
            raise ValueError(f"chunk must be (N, {self.chunk_size}, A), got {tuple(chunk.shape)}")
        if self._chunks and self._chunks[-1].shape != chunk.shape:
            raise ValueError(
                f"chunk shape changed from {tuple(self._chunks[-1].shape)} to {tuple(chunk.shape)} "
                "within an episode; call reset() between episodes"
            )
        # The chunk made j steps ago predicts the current step at its index j; deque(maxlen=H)
        # drops the chunk made H steps ago, the first one that no longer covers this step.
        self._chunks.append(chunk)
        n = len(self._chunks)
        preds = torch.stack([c[:, n - 1 - i] for i, c in enumerate(self._chunks)])  # (n, N, A)
        weights = torch.exp(-self.k * torch.arange(n, dtype=preds.dtype, device=preds.device))
        weights = weights / weights.sum()
        return torch.einsum("i,ina->na", weights, preds)


class ActionChunkExecutor:
    """One action per step from chunks, in one of ``EXECUTION_MODES`` (module docstring).

    Usage per control step: ``if ex.needs_chunk(): chunk = predict(...)``, then
    ``action = ex.step(chunk_or_None)``.
    """

    def __init__(self, mode: str, chunk_size: int, k: float = 0.01):
        if mode not in EXECUTION_MODES:
            raise ValueError(f"execution mode must be one of {EXECUTION_MODES}, got {mode!r}")
        self.mode = mode
        self.chunk_size = chunk_size
        self.aggregator = TemporalAggregator(chunk_size, k) if mode == "temporal_aggregation" else None
        self._queue: Tensor | None = None  # open_loop: the actions (N, n_left, A) still to run

    def reset(self) -> None:
        if self.aggregator is not None:
            self.aggregator.reset()
        self._queue = None

    def needs_chunk(self) -> bool:
        return self.mode != "open_loop" or self._queue is None or self._queue.shape[1] == 0

    def step(self, chunk: Tensor | None) -> Tensor:
        """The action (N, A) for this step; ``chunk`` (N, H, A) is required when
        ``needs_chunk()`` and ignored otherwise."""
        need = self.needs_chunk()
        if need and chunk is None:
            raise ValueError(f"{self.mode} needs a new chunk at this step")
        if self.mode == "temporal_aggregation":
            return self.aggregator(chunk)
        if self.mode == "first_action":
            return chunk[:, 0]
        if need:
            if self._queue is not None and self._queue.shape[0] != chunk.shape[0]:
                raise ValueError("number of envs changed within an episode; call reset()")
            self._queue = chunk
        action, self._queue = self._queue[:, 0], self._queue[:, 1:]
        return action
