"""Figure commands (taga_mj.media.figures) on the stored short walk."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from taga_mj.model.body import segments as B
from taga_mj.media import figures as F

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def written(shared_short_run_dir):
    run_dir = shared_short_run_dir
    out = run_dir / "figs"
    return F.main(run_dir, out, fine=False), out


def test_every_figure_is_written_as_png_and_svg(written):
    paths, out = written
    names = {p.stem for p in paths}
    assert len(names) == len(F.FIGURES) + 1                 # and Fig. 17, how it starts
    for prefix, _ in F.FIGURES + (("fig17", F.fig_start),):
        assert any(n.startswith(prefix) for n in names), prefix
    for p in paths:
        assert p.exists() and p.parent == out
        assert p.stat().st_size > 5000, p
        head = p.read_bytes()[:200]
        if p.suffix == ".png":
            assert head.startswith(PNG_MAGIC)
        else:
            assert p.suffix == ".svg" and b"<svg" in p.read_bytes()[:2000]
    assert not [q for q in out.iterdir() if q.name.startswith(".")]   # no temporary files left


def test_figures_differ_from_each_other(written):
    paths, _ = written
    digests = [hashlib.sha256(p.read_bytes()).hexdigest() for p in paths if p.suffix == ".png"]
    assert len(set(digests)) == len(digests)


def test_titles_name_what_is_plotted_with_units(written):
    paths, _ = written
    svg = {p.stem: p.read_text() for p in paths if p.suffix == ".svg"}
    assert "Fig. 13" in svg["fig13_joint_torques"] and "[N m]" in svg["fig13_joint_torques"]
    assert "[body weights]" in svg["fig14_segments_grf"]
    assert "[deg/s]" in svg["fig08_phase_portraits"]
    assert "CC BY 4.0" in svg["fig15_human_comparison"]
    assert "speed and length of each step" in svg["fig17_steps_and_start"]
    assert "COP and COG" in svg["fig17_steps_and_start"]


def test_stick_figure_segments_meet_at_the_joints(cfg, geom):
    q, _ = B.initial_state(cfg, geom)
    seg = F.stick_segments(q, cfg)
    pairs = (("pelvis", "thigh_r"), ("pelvis", "thigh_l"), ("thigh_r", "shank_r"),
             ("thigh_l", "shank_l"))
    for a, b in pairs:
        np.testing.assert_allclose(seg[a][-1], seg[b][0], atol=1e-9)
    np.testing.assert_allclose(seg["hat"][-1], seg["pelvis"][0], atol=1e-9)
    for s in ("r", "l"):                                  # the ankle ends the shank
        np.testing.assert_allclose(seg[f"shank_{s}"][-1], seg[f"foot_{s}"][0], atol=1e-9)
    # the HAT's head end is l_H1 + l_H2 above the trunk joint along its axis
    assert np.linalg.norm(seg["hat"][1] - seg["hat"][0]) == pytest.approx(
        cfg.body.l_H1 + cfg.body.l_H2)


def test_a_run_with_cycles_but_none_steady_gets_fig17_only(shared_short_run_dir, tmp_path,
                                                            monkeypatch, capsys):
    """A start or a stop: gait cycles, none after the transient; the cycle
    figures need a steady cycle, so only Fig. 17 is written, and stderr says why. A run
    without any cycle is still refused (tests/test_run_files.py)."""
    from types import SimpleNamespace

    from taga_mj.errors import ConfigError

    def refuse(run, fine=True):
        raise ConfigError("no complete gait cycle in the run")

    monkeypatch.setattr(F, "analyse", refuse)
    monkeypatch.setattr(F, "run_events", lambda run: SimpleNamespace(
        cycles=np.ones((2, 2)), steady_cycles=np.zeros((0, 2))))
    paths = F.main(shared_short_run_dir, tmp_path / "f", fine=False)
    assert sorted(p.name for p in paths) == ["fig17_steps_and_start.png",
                                             "fig17_steps_and_start.svg"]
    assert "Fig. 17 only" in capsys.readouterr().err
    monkeypatch.setattr(F, "run_events", lambda run: SimpleNamespace(
        cycles=np.zeros((0, 2)), steady_cycles=np.zeros((0, 2))))
    with pytest.raises(ConfigError):
        F.main(shared_short_run_dir, tmp_path / "g", fine=False)
    assert not (tmp_path / "g").exists()
