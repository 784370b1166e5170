"""policies.attention computes what torch's nn.MultiheadAttention / nn.Dropout compute."""

import pytest
import torch

from roboagent_study.policies.attention import Dropout, MultiheadAttention, dropout_mask


def _pair(d=32, heads=4, dropout=0.0):
    torch.manual_seed(0)
    ours = MultiheadAttention(d, heads, dropout)
    stock = torch.nn.MultiheadAttention(d, heads, dropout=dropout, batch_first=True)
    stock.load_state_dict(ours.state_dict())  # same state dict keys
    return ours, stock


@pytest.mark.parametrize("padded", [False, True])
def test_inference_matches_stock_attention(padded):
    ours, stock = _pair()
    q, kv = torch.randn(3, 5, 32), torch.randn(3, 7, 32)
    pad = torch.zeros(3, 7, dtype=torch.bool)
    if padded:
        pad[0, 4:] = pad[2, 1:] = True
    mask = pad if padded else None
    got = ours.eval()(q, kv, kv, key_padding_mask=mask)[0]
    want = stock.eval()(q, kv, kv, key_padding_mask=mask, need_weights=False)[0]
    torch.testing.assert_close(got, want, rtol=1e-5, atol=1e-6)


def test_training_path_matches_stock_attention_when_nothing_is_dropped():
    # p below 1/65536 drops nothing: the explicit training math equals the stock module's
    ours, stock = _pair(dropout=1e-9)
    q, kv = torch.randn(2, 4, 32, requires_grad=True), torch.randn(2, 6, 32)
    pad = torch.zeros(2, 6, dtype=torch.bool)
    pad[1, 3:] = True
    got = ours.train()(q, kv, kv, key_padding_mask=pad)[0]
    want = stock.eval()(q, kv, kv, key_padding_mask=pad, need_weights=False)[0]
    torch.testing.assert_close(got, want, rtol=1e-5, atol=1e-6)
    got.sum().backward()
    assert q.grad is not None and torch.isfinite(q.grad).all()


def test_dropout_drops_p_and_keeps_the_mean():
    torch.manual_seed(0)
    x = torch.ones(400, 1000)
    y = Dropout(0.1).train()(x)
    assert (y == 0).float().mean().item() == pytest.approx(0.1, abs=0.003)
    assert y.mean().item() == pytest.approx(1.0, abs=0.01)
    assert torch.unique(y).tolist() == pytest.approx([0.0, 1 / 0.9])
    assert torch.equal(Dropout(0.1).eval()(x), x)


def test_dropout_mask_is_seeded_and_uses_every_draw():
    torch.manual_seed(3)
    a = dropout_mask(torch.Size([7, 9]), 0.5, "cpu", torch.float32)
    torch.manual_seed(3)
    b = dropout_mask(torch.Size([7, 9]), 0.5, "cpu", torch.float32)
    assert torch.equal(a, b)
    # the four 16-bit draws of one word are independent: neighbours are not all equal
    m = dropout_mask(torch.Size([100000]), 0.5, "cpu", torch.float32).view(-1, 4)
    assert (m[:, 0] != m[:, 1]).float().mean().item() == pytest.approx(0.5, abs=0.01)


def test_dropout_rejects_a_bad_probability():
    with pytest.raises(ValueError, match="1.0"):
        Dropout(1.0)
