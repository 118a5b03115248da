"""scripts/group_c.py: its scopes scale what they name, its claims' scope is the claims'
group, and its table says "meets" only when both of the paper's bounds walk."""

import dataclasses
import importlib.util
from pathlib import Path

import pytest

from taga_mj.config.load import load_config
from taga_mj.studies import robustness as R

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "group_c.py"


@pytest.fixture(scope="module")
def gc():
    spec = importlib.util.spec_from_file_location("group_c", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_claims_scope_is_the_claims_group(gc):
    assert gc.SCOPES["J(c), all six (the claims' group)"] == R.GROUPS["connections (c)"][1]
    base = load_config("default")
    assert gc.scaled(base, gc.J_C, 1.7) == R.scaled(base, "connections (c)", 1.7)


@pytest.mark.parametrize("scope", ["w_1", "w0_24 = w0_26 (hip extensors to trunk extensor)",
                                   "every weight of eq. 8: J(c) and w_flex_ext"])
def test_a_scope_scales_its_fields_and_nothing_else(gc, scope):
    base = load_config("default")
    out = gc.scaled(base, gc.SCOPES[scope], 2.0)
    for group in ("connections", "oscillator"):
        a, b = getattr(base, group), getattr(out, group)
        for f in dataclasses.fields(a):
            va, vb = getattr(a, f.name), getattr(b, f.name)
            if f.name in gc.SCOPES[scope]:
                assert vb == 2.0 * va, f.name
            else:
                assert vb == va, f.name
    assert dataclasses.replace(out, connections=base.connections,
                               oscillator=base.oscillator) == base


def test_the_table_meets_only_with_both_bounds(gc):
    def side(scope, s, b):
        return {"scope": scope, "side": s, "bound": b, "first_fail": b + 0.01}
    result = {"bounds": [side("a", "low", 0.5), side("a", "high", 2.0),
                         side("b", "low", 0.5), side("b", "high", 1.99)]}
    rows = [line for line in gc.markdown(result).splitlines() if line.startswith("| a |")
            or line.startswith("| b |")]
    assert rows[0].endswith("| yes |") and rows[1].endswith("| no |")


def test_the_trunk_oscillator_reaches_no_limb_neuron():
    """The route the trunk-hip connection's analysis rests on: no trunk neuron (1, 2) feeds
    a limb neuron (3-14) through w0 (list J(b)-(c)) or eq. 27's Q; the trunk extensor
    receives the hip extensors (w0_24 = w0_26)."""
    import numpy as np

    from taga_mj.model.neural import rhythm

    cfg = load_config("default")
    W = rhythm.fixed_weights(cfg.oscillator, cfg.connections)
    assert not W[2:, :2].any()
    assert W[1, 3] == W[1, 5] == cfg.connections.w_trunk_hip != 0
    rng = np.random.default_rng(0)
    for _ in range(20):
        s_g = np.zeros(6)
        s_g[rng.integers(6)] = 1.0
        fu = rng.uniform(0, 5, 14)
        other = fu.copy()
        other[:2] = rng.uniform(0, 5, 2)
        a = rhythm.couplings_of(s_g, fu, 0.1, 0.2)
        b = rhythm.couplings_of(s_g, other, 0.1, 0.2)
        assert np.array_equal(a[2:], b[2:])
