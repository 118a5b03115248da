"""Figure commands (taga_mj.media.figures) on the stored short walk."""

from __future__ import annotations

import numpy as np
import pytest

from taga_mj.model.body import segments as B
from taga_mj.media import figures as F

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def drawn(shared_short_run_dir):
    """Every figure of the stored short walk, written, and each one's Figure (captured
    as F.save writes it): (paths, out, {name: fig}, the analysis)."""
    run_dir = shared_short_run_dir
    out = run_dir / "figs"
    figs: dict = {}
    analysed: list = []
    save, analyse = F.save, F.analyse
    mp = pytest.MonkeyPatch()
    mp.setattr(F, "save", lambda fig, o, name: (figs.__setitem__(name, fig), save(fig, o, name))[1])
    mp.setattr(F, "analyse", lambda run, **kw: (analysed.append(analyse(run, **kw)),
                                                analysed[-1])[1])
    try:
        paths = F.main(run_dir, out, fine=False)
    finally:
        mp.undo()
    return paths, out, figs, analysed[0]


@pytest.fixture(scope="module")
def written(drawn):
    return drawn[0], drawn[1]


def _lines(ax) -> list[np.ndarray]:
    """The data lines of an axes (x, y stacked), without the event and zero markers."""
    out = []
    for ln in ax.get_lines():
        x, y = (np.asarray(v, float) for v in ln.get_data())
        if len(x) > 2:
            out.append(np.vstack([x, y]))
    return out


def test_every_figure_is_written_as_png_and_svg(written):
    paths, out = written
    names = {p.stem for p in paths}
    assert len(names) == len(F.FIGURES) + 1                 # and Fig. 17, how it starts
    for prefix, _ in F.FIGURES + (("fig17", F.fig_start),):
        assert any(n.startswith(prefix) for n in names), prefix
    for p in paths:
        assert p.exists() and p.parent == out
        head = p.read_bytes()[:200]
        if p.suffix == ".png":
            assert head.startswith(PNG_MAGIC)
        else:
            assert p.suffix == ".svg" and b"<svg" in p.read_bytes()[:2000]
    assert not [q for q in out.iterdir() if q.name.startswith(".")]   # no temporary files left


def test_every_figure_draws_data_of_its_own(drawn):
    """Each figure draws finite, varying curves, and no two figures draw the same first
    curve (a figure drawn from the wrong series would repeat another's)."""
    _, _, figs, _ = drawn
    assert set(figs) == {p.stem for p in drawn[0]}
    firsts = {}
    for name, fig in figs.items():
        curves = [c for ax in fig.axes for c in _lines(ax)]
        assert curves, name
        for c in curves:
            y = c[1][np.isfinite(c[1])]
            assert len(y) > 2, name
        assert any(np.ptp(c[1][np.isfinite(c[1])]) > 0 for c in curves), name
        firsts[name] = curves[0][1].tobytes()
    assert len(set(firsts.values())) == len(firsts)


def test_fig13_draws_the_torques_of_the_analysis_and_their_sum(drawn):
    """Fig. 13: row j, columns A, B, C are the mean cycle of T_a, T_p and their total for
    joint j, as the analysis of the run has them; the total drawn is A + B."""
    _, _, figs, ga = drawn
    axes = np.array(figs["fig13_joint_torques"].axes).reshape(len(F.FIG13_JOINTS), 3)
    for r, j in enumerate(F.FIG13_JOINTS):
        a, b, c = (_lines(ax)[0] for ax in axes[r])
        np.testing.assert_array_equal(a[1], ga.profiles["T_a_" + j].mean)
        np.testing.assert_array_equal(b[1], ga.profiles["T_p_" + j].mean)
        # the stored walk is float32: the sum agrees to its precision
        np.testing.assert_allclose(c[1], a[1] + b[1], rtol=1e-5, atol=1e-5)
        np.testing.assert_array_equal(a[0], ga.profiles["T_a_" + j].pct)


def test_fig14_draws_the_right_foot_s_ground_force_of_the_records(drawn):
    """Fig. 14B: the vertical and fore-aft force of the right foot's heel and toe (eq. 11)
    over the gait cycle, in body weights: its cycle mean is the records' mean over the
    same steady cycles, within the resampling's error."""
    _, _, figs, ga = drawn
    vert, fore = _lines(figs["fig14_segments_grf"].axes[1])[:2]
    run = ga.run
    weight = float(np.sum(B.Geometry.from_params(run.cfg.body).mass)) * 9.8
    k = [i for i, n in enumerate(B.CONTACTS) if n.endswith("_r")]
    fy = run["F_g"][:, k, 1].sum(axis=1) / weight
    means = []
    for a, b in ga.cycles:
        w = (run.t >= a) & (run.t < b)
        means.append(fy[w].mean())
    assert np.mean(vert[1]) == pytest.approx(np.mean(means), rel=0.05)
    assert np.max(vert[1]) > 0.8 and np.min(vert[1]) == pytest.approx(0.0, abs=1e-6)
    assert abs(np.mean(fore[1])) < 0.1
    # the right foot's: on the ground from its strike (0 %) to its toe-off, off after
    off = ga.phases["toe_off_r"]
    assert np.all(vert[1][(vert[0] > 5) & (vert[0] < off - 5)] > 0.05)
    assert np.all(vert[1][(vert[0] > off + 5) & (vert[0] < 95)] < 0.02)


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
