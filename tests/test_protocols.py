"""The protocol's box (taga_mj/studies/protocols.py): the unit cube of its named numbers,
and a protocol read back from a file or a search's record."""

from __future__ import annotations

import json

import numpy as np
import pytest

from taga_mj.errors import ConfigError
from taga_mj.studies import protocols as P

BOX = P.Box(("a", "b"), (0.0, -2.0), (10.0, 2.0))


def test_the_box_maps_the_unit_cube_to_the_protocol_and_back():
    p = BOX.values(np.array([0.25, 0.75]))
    assert p == {"a": 2.5, "b": 1.0}
    assert np.allclose(BOX.coordinates(p), [0.25, 0.75])
    assert BOX.values(np.array([-1.0, 2.0])) == {"a": 0.0, "b": 2.0}      # clipped
    assert BOX.cma_bounds() == [0.0, 1.0] and BOX.n == 2 and BOX.bound == 1.0
    assert np.array_equal(BOX.lower, [0, 0]) and np.array_equal(BOX.upper, [1, 1])


def test_a_bad_box_or_point_is_refused_naming_it():
    with pytest.raises(ConfigError, match="no b"):
        BOX.coordinates({"a": 1.0})
    with pytest.raises(ValueError, match="shape"):
        BOX.values(np.zeros(3))
    with pytest.raises(ValueError, match="b: its low end"):
        P.Box(("a", "b"), (0.0, 1.0), (1.0, 1.0))
    with pytest.raises(ValueError, match="2 names has 1 low"):
        P.Box(("a", "b"), (0.0,), (1.0, 1.0))


def test_protocol_of_reads_a_dict_or_a_search_s_best(tmp_path):
    f = tmp_path / "search.json"
    f.write_text(json.dumps({"best": {"score": 1.0, "protocol": {"a": 1.0, "b": 0.0}}}))
    assert P.protocol_of(str(f)) == {"a": 1.0, "b": 0.0}
    t = tmp_path / "tune.json"
    t.write_text(json.dumps({"best": {"objective": 1.0, "params": {"a": 2.0, "b": 0.5}}}))
    assert P.protocol_of(str(t)) == {"a": 2.0, "b": 0.5}
    c = tmp_path / "check.json"
    c.write_text(json.dumps({"protocol": {"a": 4.0, "b": 1.5}, "settings": []}))
    assert P.protocol_of(str(c)) == {"a": 4.0, "b": 1.5}
    assert P.protocol_of('{"a": 3.0, "b": 1.0}') == {"a": 3.0, "b": 1.0}
