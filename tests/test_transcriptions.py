"""The transcription-doubt campaign (taga_mj.studies.transcriptions): the table of printed
numbers, the misreading generator, and the campaign's stages on a stand-in task (no
simulation; the campaign itself is `taga-mj experiment transcriptions`, README
"Transcription doubts")."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest

from taga_mj import cli
from taga_mj.studies import transcriptions as T
from taga_mj.sim.engines.factory import Scheme
from taga_mj.errors import ConfigError
from taga_mj.config.params import apply_overrides, paper_config


def values(text):
    return {s: set(k) for s, k in T.misreadings(text)}


# -- the generator --------------------------------------------------------------------

def test_misreadings_of_a_two_digit_integer():
    assert values("32") == {
        "42": {"digit 1 +1"}, "22": {"digit 1 -1"}, "33": {"digit 2 +1"},
        "31": {"digit 2 -1"}, "2": {"digit 1 dropped"}, "3": {"digit 2 dropped"},
        "332": {"digit 1 doubled"}, "322": {"digit 2 doubled"},
        "23": {"digits 1-2 swapped"}, "3.2": {"point left"}, "320": {"point right"},
        "-32": {"sign gained"}}


def test_misreadings_of_a_negative_number_lose_the_sign_and_keep_digits_in_range():
    assert values("-2.0") == {
        "-3.0": {"digit 1 +1"}, "-1.0": {"digit 1 -1"}, "-2.1": {"digit 2 +1"},
        "-0.0": {"digit 1 dropped"}, "-22.0": {"digit 1 doubled"},
        "-0.20": {"point left"}, "-20.0": {"point right"}, "2.0": {"sign lost"}}


def test_misreadings_are_deduplicated_by_value_and_leave_out_the_printed_value():
    m = values("0.0933")
    # dropping the leading-zero-after-point and moving the point right read the same
    assert m["0.933"] == {"digit 2 dropped", "point right"}
    assert m["0.00933"] == {"digit 2 doubled", "point left"}
    assert m["0.0393"] == {"digits 3-4 swapped"}          # not across the point
    assert "0.933" in m and "9.033" not in m
    assert all(float(s) != 0.0933 for s in m)
    assert len({float(s) for s in m}) == len(m)
    # "1000.0": dropping or doubling a zero of the fraction gives 1000 again
    k = values("1000.0")
    assert all(float(s) != 1000.0 for s in k)
    assert k["100.0"] >= {"digit 2 dropped", "point left", "digits 1-2 swapped"}
    # 0.0: only the digits up; -0.0 is the printed value
    assert values("0.0") == {"1.0": {"digit 1 +1"}, "0.1": {"digit 2 +1"}}


def test_the_point_moves_with_a_leading_or_trailing_zero():
    assert "9.84" in values("0.984") and "0.0984" in values("0.984")
    assert "10.0" in values("1.0") and "0.10" in values("1.0")
    assert "300000.0" in values("30000.0")


def test_a_string_that_is_not_a_printed_number_is_refused():
    for bad in ("1e3", "1.2.3", "", "abc"):
        with pytest.raises(ValueError):
            T.misreadings(bad)


# -- the table ------------------------------------------------------------------------

def test_every_table_key_is_a_configuration_key():
    cfg = paper_config()
    for tok in T.TOKENS:
        for key in tok.keys:
            group, name = key.split(".")
            assert name in {f.name for f in dataclasses.fields(getattr(cfg, group))}, key
        apply_overrides(cfg, {k: tok.value for k in tok.keys})


def test_the_table_reproduces_the_published_values_exactly():
    cfg = paper_config()
    for tok in T.TOKENS:
        for key in tok.keys:
            group, name = key.split(".")
            assert getattr(getattr(cfg, group), name) == tok.value, (tok, key)


def test_the_table_covers_every_value_of_lists_J_and_K_once():
    cfg = paper_config()
    # the values of lists J and K: every number of these groups but those printed in
    # the equations (0.5760 of eq. 12, 0.9948 of eq. 28) or not printed (the terrain,
    # the contact-diagnosis switches)
    not_in_lists = {"passive.ankle_neutral", "sensory.theta_f0", "sensory.cop_x",
                    "ground.terrain", "ground.height", "ground.slope", "ground.amplitude",
                    "ground.wavelength", "ground.x0", "ground.damping", "ground.spring_ramp",
                    "ground.tangential", "ground.b_t", "ground.seed"}
    groups = ("body", "passive", "muscle", "ground", "oscillator", "connections",
              "rhythmic", "sensory", "impedance", "initial")
    # ... and the readings (choice fields: switches of taga_mj.studies.readings), not numbers
    expected = {f"{g}.{f.name}" for g in groups for f in dataclasses.fields(getattr(cfg, g))
                if f.metadata.get("kind") != "choice"}
    keys = [k for tok in T.TOKENS for k in tok.keys]
    assert len(keys) == len(set(keys))
    assert set(keys) == expected - not_in_lists
    # the one number printed for eight connections sets both fields that hold it
    w = [t for t in T.TOKENS if len(t.keys) > 1]
    assert [t.text for t in w] == ["-1.0"] and w[0].list == "J(c)"
    # so there is one token per printed number: a key each, but the shared one's
    assert len(T.TOKENS) == len(expected - not_in_lists) - (len(w[0].keys) - 1)


def test_time_constants_misread_the_denominator_only():
    tok = next(t for t in T.TOKENS if t.keys == ("oscillator.tau_trunk",))
    assert tok.text == "1/32" and tok.part == "32" and tok.value == 1 / 32
    ms = T.all_misreadings(tokens=[tok])
    assert {m.text for m in ms} == {f"1/{s}" for s, _ in T.misreadings("32")}
    m = next(m for m in ms if m.text == "1/23")
    assert m.value == 1 / 23 and m.refused is None
    assert "oscillator.tau_trunk" in next(m for m in ms if m.text == "1/-32").refused


def test_refused_values_are_listed_not_run():
    ms = T.all_misreadings()
    refused = [m for m in ms if m.refused]
    assert any(m.token.keys == ("body.m_H",) and m.text == "-38.0" for m in refused)
    assert any(m.token.keys == ("body.alpha2",) and m.value > math.pi for m in refused)
    for m in refused:
        with pytest.raises(ConfigError):
            apply_overrides(paper_config(), m.params)
    tok = T.Printed("J(b)", "test", "1/1", ("oscillator.tau_trunk",), "reciprocal")
    zero = [m for m in T.all_misreadings(tokens=[tok]) if m.text == "1/0"]
    assert zero and zero[0].refused == "1/0 is 1/0" and zero[0].value is None


# -- the campaign, on a stand-in task -------------------------------------------------

@dataclasses.dataclass(frozen=True)
class FakeTask:
    """Walks (60 s) where u7 < 0 or y2 > 0.985, survives 4 s where y2 > 0.984, falls
    otherwise; counts its calls in a file."""

    duration: float
    sets: tuple = ()
    log: str = ""
    scheme: Scheme = Scheme()          # as WalkTask's (the campaign records it)

    def __call__(self, point):
        with open(self.log, "a") as f:
            f.write(json.dumps(point.params) + "\n")
        p = point.params
        u7, y2 = p.get("initial.u7", 1.0), p.get("initial.y2", 0.984)
        both = "initial.u7" in p and "initial.y2" in p
        walks = (u7 < 0 or y2 > 0.985) and not both
        alive = walks or y2 > 0.984
        if self.duration < 10:
            status = "stalled" if alive else "fell"
        else:
            status = "walking" if walks else "fell"
        return {"status": status, "t_fall": None if status != "fell" else 1.2,
                "t_end": self.duration if status != "fell" else 1.2,
                "speed_mps": 1.1 if walks else 0.5, "cycle_period_s": 1.13,
                "cycle_period_cv": 1e-4, "heel_first": walks, "state_sequence_ok": walks}


def _fake(monkeypatch, tmp_path):
    log = tmp_path / "calls.log"
    monkeypatch.setattr(T, "_walk_task",
                        lambda d, sets, engine: FakeTask(d, tuple(sets), str(log)))
    toks = [t for t in T.TOKENS if t.keys in (("initial.u7",), ("initial.y2",))]
    return toks, log


def test_the_campaign_runs_its_three_stages_and_resumes(monkeypatch, tmp_path):
    toks, log = _fake(monkeypatch, tmp_path)
    out = tmp_path / "out"
    res = T.run(out, jobs=1, tokens=toks, progress=False)
    c = res["counts"]
    n_u7, n_y2 = len(T.misreadings("1.0")), len(T.misreadings("0.984"))
    assert c["tokens"] == 2 and c["misreadings"] == c["run"] == n_u7 + n_y2
    walkers = {(m["printed"], m["misread"]) for m in res["misreadings"]
               if m["stage2"] and m["stage2"]["status"] == "walking"}
    y2_walk = {("0.984", s) for s, _ in T.misreadings("0.984") if float(s) > 0.985}
    assert walkers == {("1.0", "-1.0")} | y2_walk
    assert c["walkers_60s"] == len(walkers)
    # survivors: the walkers and y2 in (0.984, 0.985]
    alive = {s for s, _ in T.misreadings("0.984") if float(s) > 0.984}
    assert c["stage1_survivors"] == 1 + len(alive)
    # pairs only across the two numbers, none of which walks (the stand-in's rule)
    assert c["pairs"] == len(res["pairs"]) > 0
    assert all(p["a"]["printed"] != p["b"]["printed"] for p in res["pairs"])
    assert c["pair_walkers_60s"] == 0
    assert res["leading"][0].startswith("initial.")
    n_calls = len(log.read_text().splitlines())
    assert n_calls == c["run"] + c["stage1_survivors"] + c["pairs"]
    # a resume runs nothing again and gives the same table
    again = T.run(out, jobs=1, tokens=toks, progress=False, resume=True)
    assert len(log.read_text().splitlines()) == n_calls
    assert again["counts"] == c
    md = T.markdown(res)
    assert "| K(b) | u_7 | `initial.u7` | 1.0 -> -1.0 | -1 | sign gained |" in md
    assert T.csv_text(res).count("\n") == c["misreadings"] + 1
    # without --resume the folder is refused; with other --set values as well
    with pytest.raises(ConfigError):
        T.run(out, jobs=1, tokens=toks, progress=False)
    with pytest.raises(ConfigError):
        T.run(out, jobs=1, tokens=toks, progress=False, resume=True,
              sets=["sim.dt=0.000125"])


def test_overrides_apply_to_every_run(monkeypatch, tmp_path):
    toks, _ = _fake(monkeypatch, tmp_path)
    seen = []
    real = T._walk_task
    monkeypatch.setattr(T, "_walk_task", lambda d, sets, engine: seen.append(sets) or
                        real(d, sets, engine))
    T.run(tmp_path / "o", jobs=1, tokens=toks[:1], progress=False,
          sets=["sim.dt=0.000125"])
    assert seen and all(s == ("sim.dt=0.000125",) for s in seen)
    with pytest.raises(ConfigError, match="sim.nope"):
        T.run(tmp_path / "o2", jobs=1, tokens=toks[:1], progress=False,
              sets=["sim.nope=1"])


def test_main_writes_the_tables_and_ctrl_c_exits_130(monkeypatch, tmp_path, capsys):
    toks, _ = _fake(monkeypatch, tmp_path)
    real = T.run
    monkeypatch.setattr(T, "run", lambda out, **kw: real(out, tokens=toks, progress=False,
                                                          **kw))
    assert T.main(tmp_path / "m", jobs=1) == 0
    for name in ("transcriptions.json", "transcriptions.csv", "transcriptions_pairs.csv",
                 "transcriptions.md"):
        assert (tmp_path / "m" / name).is_file()
    m = tmp_path / "m"
    res = json.loads((m / "transcriptions.json").read_text())
    n = len(T.misreadings("1.0")) + len(T.misreadings("0.984"))
    assert res["counts"]["tokens"] == 2 and res["counts"]["misreadings"] == n
    assert len(res["misreadings"]) == n and res["counts"]["pairs"] == len(res["pairs"])
    assert (m / "transcriptions.csv").read_text() == T.csv_text(res)
    assert (m / "transcriptions_pairs.csv").read_text() == T.pairs_csv_text(res)
    assert (m / "transcriptions.md").read_text() == T.markdown(res) + "\n"
    assert "| K(b) | u_7 | `initial.u7` | 1.0 -> -1.0 | -1 | sign gained |" in T.markdown(res)

    def interrupted(out, **kw):
        raise KeyboardInterrupt
    monkeypatch.setattr(T, "run", interrupted)
    assert T.main(tmp_path / "m2", jobs=1) == 130
    assert "--resume" in capsys.readouterr().err


def test_the_command_line_refuses_a_bad_set_with_one_line(tmp_path, capsys):
    rc = cli.main(["experiment", "transcriptions", "--out", str(tmp_path / "x"),
                   "--set", "body.m_H=-1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "body.m_H" in err[0]
    assert not (tmp_path / "x" / "stage1").exists()


def test_the_command_line_passes_jobs_resume_and_sets(monkeypatch, tmp_path):
    got = {}
    monkeypatch.setattr(T, "main", lambda out, jobs=None, dask=None, resume=False, sets=():
                        got.update(out=out, jobs=jobs, resume=resume, sets=sets) or 0)
    assert cli.main(["experiment", "transcriptions", "--out", str(tmp_path / "y"),
                     "--jobs", "1", "--resume", "--set", "sim.dt=0.000125"]) == 0
    assert got["jobs"] == 1 and got["resume"] is True and got["sets"] == ("sim.dt=0.000125",)


def test_the_number_of_misreadings_and_refusals_of_the_published_table():
    # deterministic from TOKENS and the generator (docs/campaigns.md, "Transcription doubts")
    ms = T.all_misreadings()
    assert len(ms) == 1073 and sum(m.refused is not None for m in ms) == 55
    assert len({(m.token, m.value) for m in ms}) == len(ms)
