"""The protocol search (taga_mj/studies/protocols.py) of the initiation and stop scripts:
its box, and a search that finds a known maximum and repeats itself from its seed."""

from __future__ import annotations

import json

import numpy as np
import pytest

from taga_mj.studies import protocols as P

BOX = P.Box(("a", "b"), np.array([0.0, -2.0]), np.array([10.0, 2.0]))


def test_the_box_maps_the_unit_cube_to_the_protocol_and_back():
    p = BOX.params(np.array([0.25, 0.75]))
    assert p == {"a": 2.5, "b": 1.0}
    assert np.allclose(BOX.x_of(p), [0.25, 0.75])
    assert BOX.params(np.array([-1.0, 2.0])) == {"a": 0.0, "b": 2.0}      # clipped


def test_protocol_of_reads_a_dict_or_a_search_s_best(tmp_path):
    f = tmp_path / "search.json"
    f.write_text(json.dumps({"best": {"score": 1.0, "protocol": {"a": 1.0, "b": 0.0}}}))
    assert P.protocol_of(str(f)) == {"a": 1.0, "b": 0.0}
    assert P.protocol_of('{"a": 3.0, "b": 1.0}') == {"a": 3.0, "b": 1.0}


def _run(seed):
    calls = []

    def score(x, n=None):                  # the maximum at a = 7, b = -1
        p = BOX.params(x)
        calls.append(n)
        return -((p["a"] - 7.0) ** 2 + (p["b"] + 1.0) ** 2)

    best, history = P.search(score, BOX, np.full(2, 0.5), seed=seed, sigma=0.2, popsize=6,
                             generations=40, random=3)
    return best, history, calls


def test_the_search_finds_the_maximum_and_repeats_itself_from_its_seed():
    best, history, calls = _run(3)
    p = BOX.params(best[1])
    assert p["a"] == pytest.approx(7.0, abs=0.05) and p["b"] == pytest.approx(-1.0, abs=0.05)
    assert calls[:3] == [1, 1, 1] and len(calls) == 3 + 40 * 6   # random samples: nominal only
    assert len(history) == 40 and history[-1]["generation"] == 39
    again = _run(3)
    assert again[0][0] == best[0] and np.array_equal(again[0][1], best[1])
    assert _run(4)[0][0] != best[0]
