"""Parameters: the paper's values, the errata, and refusal of bad input."""

from __future__ import annotations

import math

import pytest

from taga_mj.errors import ConfigError
from taga_mj.config.load import load_config
from taga_mj.config.params import paper_config


def test_printed_inertias_are_uniform_rods_of_the_half_lengths(cfg):
    # reading thigh_inertia: I = m (2 l)^2 / 12 reproduces the printed inertias, so the
    # printed "l_t = 0.0933" is I_t and l_* are half-lengths.
    b = cfg.body
    assert b.I_t == pytest.approx(b.m_t * (2 * b.l_t) ** 2 / 12, rel=1e-3)
    assert b.I_s == pytest.approx(b.m_s * (2 * b.l_s) ** 2 / 12, rel=3e-3)
    assert b.I_H == pytest.approx(b.m_H * (2 * b.l_H2) ** 2 / 12, rel=1e-3)


def test_errata_readings(cfg):
    o = cfg.oscillator
    assert o.tau_prime_limb == pytest.approx(1 / 1.494)           # reading tau_limb_line
    assert o.tau_prime_limb / o.tau_limb == pytest.approx(12.05, rel=1e-3)
    assert o.tau_prime_trunk / o.tau_trunk == pytest.approx(12.05, rel=1e-3)
    # reading foot_neutral: 0.5760 of eq. 12 is pi/2 - 0.9948 of eq. 28
    assert cfg.passive.ankle_neutral == pytest.approx(math.pi / 2 - cfg.sensory.theta_f0, abs=5e-5)
    assert (cfg.muscle.eps1, cfg.muscle.eps2, cfg.muscle.eps3) == (1.0, 0.5, 1.0)  # reading epsilons


def test_total_mass_is_an_adult_man(geom):
    assert geom.total_mass == pytest.approx(70.0)


def test_overrides_from_set_and_toml(tmp_path):
    f = tmp_path / "load.toml"
    f.write_text('base = "paper"\nname = "heavy"\n[body]\nm_H = 48.0\n[sensory]\ncop_x = "latched"\n')
    c = load_config(str(f), ["rhythmic.p5=16.5", "ground.terrain=slope", "ground.slope=0.05"])
    assert c.name == "heavy"
    assert c.body.m_H == 48.0 and c.rhythmic.p5 == 16.5
    assert c.sensory.cop_x == "latched" and c.ground.terrain == "slope"
    assert c.body.m_p == paper_config().body.m_p  # untouched values stay the paper's


@pytest.mark.parametrize("expr, words", [
    ("body.m_H=-1", ["body.m_H", "> 0"]),
    ("body.mass=3", ["body.mass", "unknown parameter"]),
    ("bodies.m_H=3", ["bodies", "unknown group"]),
    ("sim.dt=0", ["sim.dt", "out of range"]),
    ("sim.dt=0.0003", ["sim.record_dt", "multiple"]),
    ("body.I_t=nan", ["body.I_t", "not finite"]),
    ("body.m_t=inf", ["body.m_t", "not finite"]),
    ("body.l_t=\"long\"", ["body.l_t", "expected a number"]),
    ("body.l_t=true", ["body.l_t", "expected a number"]),
    ("sensory.cop_x=middle", ["sensory.cop_x", "current", "latched"]),
    ("m_H=3", ["group.name"]),
    ("body.m_H", ["group.name=value"]),
])
def test_bad_overrides_name_the_key(expr, words):
    with pytest.raises(ConfigError) as e:
        load_config(None, [expr])
    for w in words:
        assert w in str(e.value)


def test_bad_files(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[body\nm_H = 3")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(str(bad))
    with pytest.raises(ConfigError, match="does not exist"):
        load_config(str(tmp_path / "missing.toml"))
    with pytest.raises(ConfigError, match="unknown configuration"):
        load_config("no-such-config")
    neg = tmp_path / "neg.toml"
    neg.write_text("[ground]\nk_g = -5.0\n")
    with pytest.raises(ConfigError, match=r"ground\.k_g"):
        load_config(str(neg))


def test_config_round_trips_through_its_dict(tmp_path):
    c = paper_config()
    d = c.to_dict()
    lines = [f'name = "{d.pop("name")}"']
    for g, vals in d.items():
        lines.append(f"[{g}]")
        for k, v in vals.items():
            lines.append(f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"')
    f = tmp_path / "all.toml"
    f.write_text("\n".join(lines) + "\n")
    assert load_config(str(f)) == c


def test_packed_fields_are_read_by_name():
    """Every field of a packed group sits at its index record's place in P (a config
    whose values are all different finds each by name), and no kernel reads a packed
    span by a literal index (config/packing.py: the index records)."""
    import dataclasses
    import re
    from pathlib import Path

    from taga_mj.config import packing as pk

    cfg = load_config("default")
    groups = {}
    for k, g in enumerate(pk.PACKED_GROUPS):
        grp = getattr(cfg, g)
        vals = {f.name: 1000.0 * k + i + 0.5 for i, f in enumerate(dataclasses.fields(grp))
                if f.metadata["kind"] != "choice"}
        groups[g] = dataclasses.replace(grp, **vals)
    P = pk.pack(dataclasses.replace(cfg, **groups))
    at = {"passive": pk.PASSIVE_AT, "muscle": pk.MUSCLE_AT, "ground": pk.GROUND_AT,
          "oscillator": pk.OSC_AT, "connections": pk.CONN_AT, "rhythmic": pk.RHY_AT,
          "sensory": pk.SENS_AT, "impedance": pk.IMP_AT, "posture": pk.POSTURE_AT,
          "extensions": pk.EXT_AT}
    n = 0
    for g, rec in at.items():
        assert rec._fields == tuple(f.name for f in dataclasses.fields(groups[g]))
        for name in rec._fields:
            i = pk.SPANS[g][0] + getattr(rec, name)
            assert i == pk.packed_index(f"{g}.{name}")
            fld = {f.name: f for f in dataclasses.fields(groups[g])}[name]
            if fld.metadata["kind"] != "choice":
                assert P[i] == getattr(groups[g], name)
                n += 1
    assert n > 50
    root = Path(pk.__file__).resolve().parent.parent
    literal = re.compile(r"\b(?:g|gp|pp|sp|op|rp|mp|ip)\[\d+\]|[A-Z]+0 \+ \d")
    hits = [f"{p.relative_to(root)}:{k + 1}" for p in (root / "model").rglob("*.py")
            for k, line in enumerate(p.read_text().splitlines()) if literal.search(line)]
    assert hits == []


def test_a_folder_given_as_a_configuration_is_named_as_one(tmp_path):
    from taga_mj.config.load import load_config
    with pytest.raises(ConfigError, match="is a folder: give a .toml file"):
        load_config(str(tmp_path))


def test_with_sim_changes_the_simulation_settings_only(cfg):
    c = cfg.with_sim(dt=0.000125, switching="held")
    assert (c.sim.dt, c.sim.switching, c.sim.record_dt) == (0.000125, "held", cfg.sim.record_dt)
    assert c.body is cfg.body and c.oscillator is cfg.oscillator and cfg.sim.dt == 0.00025
