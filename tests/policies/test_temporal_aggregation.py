import math

import pytest
import torch

from roboagent_study.policies.temporal_aggregation import ActionChunkExecutor, TemporalAggregator


def offline_average(chunks, t, k):
    """By hand: every chunk made at s <= t < s + H, oldest (smallest s) first with i = 0."""
    H = chunks[0].shape[1]
    num, den = 0.0, 0.0
    for i, s in enumerate(range(max(0, t - H + 1), t + 1)):
        w = math.exp(-k * i)
        num = num + w * chunks[s][:, t - s]
        den += w
    return num / den


@pytest.mark.parametrize("k", [0.01, 0.5, 0.0])
def test_aggregator_equals_offline_weighted_average(k):
    g = torch.Generator().manual_seed(0)
    T, N, H, A = 13, 2, 5, 3
    chunks = [torch.randn(N, H, A, generator=g, dtype=torch.float64) for _ in range(T)]
    agg = TemporalAggregator(H, k)
    for t in range(T):
        got = agg(chunks[t])
        torch.testing.assert_close(got, offline_average(chunks, t, k), rtol=1e-12, atol=1e-12)


def test_oldest_prediction_weighs_most():
    agg = TemporalAggregator(chunk_size=2, k=1.0)
    agg(torch.zeros(1, 2, 1))  # made at t=0, predicts 0 for t=1
    out = agg(torch.ones(1, 2, 1))  # made at t=1, predicts 1 for t=1
    assert out.item() == pytest.approx(math.exp(-1.0) / (1 + math.exp(-1.0)))


def test_first_step_is_the_first_action_and_reset_forgets():
    agg = TemporalAggregator(3, 0.01)
    c = torch.arange(6.0).view(1, 3, 2)
    assert torch.equal(agg(c), c[:, 0])
    agg(torch.zeros(1, 3, 2))
    agg.reset()
    assert torch.equal(agg(c), c[:, 0])


def test_aggregator_rejects_bad_shapes():
    agg = TemporalAggregator(3)
    with pytest.raises(ValueError, match="chunk must be"):
        agg(torch.zeros(1, 4, 2))
    agg(torch.zeros(1, 3, 2))
    with pytest.raises(ValueError, match="reset"):
        agg(torch.zeros(2, 3, 2))
    with pytest.raises(ValueError, match="k must be >= 0"):
        TemporalAggregator(3, k=-1)


def test_open_loop_runs_the_chunk_then_replans():
    ex = ActionChunkExecutor("open_loop", chunk_size=3)
    c1, c2 = torch.randn(2, 3, 4), torch.randn(2, 3, 4)
    outs = []
    for t in range(6):
        assert ex.needs_chunk() == (t % 3 == 0)
        outs.append(ex.step((c1 if t < 3 else c2) if ex.needs_chunk() else None))
    assert all(torch.equal(outs[j], c1[:, j]) for j in range(3))
    assert all(torch.equal(outs[3 + j], c2[:, j]) for j in range(3))
    ex.reset()
    assert ex.needs_chunk()


def test_first_action_replans_every_step():
    ex = ActionChunkExecutor("first_action", chunk_size=3)
    c = torch.randn(1, 3, 2)
    assert ex.needs_chunk()
    assert torch.equal(ex.step(c), c[:, 0])
    assert ex.needs_chunk()


def test_executor_errors():
    with pytest.raises(ValueError, match="execution mode"):
        ActionChunkExecutor("bogus", 3)
    with pytest.raises(ValueError, match="needs a new chunk"):
        ActionChunkExecutor("temporal_aggregation", 3).step(None)
