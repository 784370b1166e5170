"""Instruction embeddings: golden values of the released code, and the two caches."""

from __future__ import annotations

import json

import numpy as np
import pytest

from roboagent_study.data import language
from roboagent_study.data.language import InstructionEncoder
from roboagent_study.reference import released_embeddings


@pytest.fixture(scope="module")
def golden():
    return released_embeddings()  # the repository's reference/ folder: never absent, never skipped


def test_reproduces_released_embeddings(golden):
    sentences = golden["instructions"]
    expected = np.asarray(golden["embeddings"], dtype=np.float64)
    assert len(sentences) == 38 and expected.shape == (38, 384)
    got = InstructionEncoder().encode_many(sentences)
    assert got.dtype == np.float32 and got.shape == (38, 384)
    np.testing.assert_allclose(np.linalg.norm(got, axis=1), 1.0, atol=1e-5)
    cos = (got * expected).sum(1) / np.linalg.norm(expected, axis=1)
    assert cos.min() > 0.999, {s: c for s, c in zip(sentences, cos) if c <= 0.999}
    # a sentence's embedding does not depend on the batch it came in
    np.testing.assert_allclose(InstructionEncoder().encode(sentences[3]), got[3], atol=1e-6)


def test_disk_cache_is_reused_without_the_model(tmp_path, monkeypatch):
    cache = tmp_path / "data" / "instruction_embeddings.json"
    monkeypatch.setattr(language, "_MEMORY", {})
    first = InstructionEncoder(cache).encode_many(["Pick butter from the drawer", "Flap open oven door"])
    payload = json.loads(cache.read_text())
    assert payload["model"] == language.MODEL_NAME
    assert sorted(payload["embeddings"]) == ["Flap open oven door", "Pick butter from the drawer"]
    assert list(tmp_path.joinpath("data").iterdir()) == [cache]  # no temporary file left

    # a fresh process (empty memory) with the model unavailable still answers from disk
    monkeypatch.setattr(language, "_MEMORY", {})

    def no_model(*_a, **_k):
        raise AssertionError("the model was loaded although every sentence is cached")

    monkeypatch.setattr(language, "load_sentence_model", no_model)
    again = InstructionEncoder(cache).encode("Flap open oven door")
    # read back exactly as embedded: the cache is not normalised a second time on reading
    assert again.dtype == np.float32 and again.tobytes() == first[1].tobytes()
    with pytest.raises(AssertionError, match="model was loaded"):
        InstructionEncoder(cache).encode("A sentence never seen")


def test_memory_cache_embeds_each_sentence_once(monkeypatch):
    calls = []

    class CountingModel:
        def encode(self, sentences, **_kw):
            calls.append(list(sentences))
            return np.ones((len(sentences), 384), dtype=np.float32)

    monkeypatch.setattr(language, "_MEMORY", {})
    monkeypatch.setattr(language, "load_sentence_model", lambda device="cpu": CountingModel())
    enc = InstructionEncoder()
    out = enc.encode_many(["a b", "c d", "a b"])
    enc.encode("c d")
    InstructionEncoder().encode("a b")
    assert calls == [["a b", "c d"]]
    assert out.shape == (3, 384)
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1.0, rtol=1e-6)  # normalised
    with pytest.raises(ValueError, match="''"):
        enc.encode("")


def test_the_disk_cache_is_read_back_as_written_not_normalised_again(tmp_path, monkeypatch):
    """A stored vector comes back bit for bit (a second unit-norm step would move it); a damaged
    entry (wrong length, not finite, far from unit norm) is dropped and recomputed."""
    rng = np.random.default_rng(0)
    v = rng.normal(size=384).astype(np.float32)
    v = (v / np.linalg.norm(v) * np.float32(1 - 1e-5)).astype(np.float32)   # re-normalising changes it
    assert not np.array_equal(language._unit(v), v)
    cache = tmp_path / "instruction_embeddings.json"
    cache.write_text(json.dumps({"model": language.MODEL_NAME, "dim": 384, "embeddings": {
        "Open the drawer": [float(x) for x in v], "Short": [0.5, 0.5], "Huge": [float(x) for x in 3 * v]}}))
    back = language._read_cache(cache)
    assert set(back) == {"Open the drawer"} and back["Open the drawer"].tobytes() == v.tobytes()
    monkeypatch.setattr(language, "_MEMORY", {})
    monkeypatch.setattr(language, "load_sentence_model", lambda *_a, **_k: pytest.fail("the model was loaded"))
    assert InstructionEncoder(cache).encode("Open the drawer").tobytes() == v.tobytes()
