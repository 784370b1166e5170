"""The stages' JSON writer: the same content gives the same bytes, whatever order it was built in."""

import json

import numpy as np
import pytest

from roboagent_study.data.files import json_text, timings_path, write_json_atomic


def test_json_is_written_with_sorted_keys_and_a_final_newline(tmp_path):
    a = write_json_atomic(tmp_path / "a.json", {"b": 1, "a": {"y": np.float32(0.5), "x": np.int64(2)}})
    b = write_json_atomic(tmp_path / "b.json", {"a": {"x": 2, "y": 0.5}, "b": 1})
    assert a.read_bytes() == b.read_bytes() and a.read_text().endswith("}\n")
    assert list(json.loads(a.read_text())) == ["a", "b"]
    assert json_text([np.arange(2)]) == "[\n [\n  0,\n  1\n ]\n]\n"
    with pytest.raises(TypeError, match="object is not JSON serialisable"):
        json_text({"a": object()})
    assert timings_path("collect").as_posix() == "results/timings/collect.json"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "b.json"]   # atomic: no temporary left
