"""The report (taga_mj.media.report) and the claims table (taga_mj.analysis.claims) on the stored
short walk and on synthetic tables."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from taga_mj.analysis.comparison import HUMAN_CURVES, SCALAR_LABELS
from taga_mj.analysis.gait_analysis import analyse
from taga_mj.analysis.run import load_run
from taga_mj.analysis import claims as C
from taga_mj.media import report as R



@pytest.fixture(scope="module")
def run_dir(shared_short_run_dir):
    return shared_short_run_dir


@pytest.fixture(scope="module")
def written(run_dir):
    return R.report(run_dir, fine=False)


def test_report_files_and_sections(written, run_dir):
    md_path, html_path = written
    assert md_path == run_dir / "report.md" and html_path == run_dir / "report.html"
    md = md_path.read_text()
    for head in ("## Gait metrics", "## Comparison with human gait: curves",
                 "## Comparison with human gait: scalar metrics", "## The collision spike",
                 "## The paper's claims, measured", "## Figures", "## Human data"):
        assert head in md, head
    assert "CC BY 4.0" in md
    for label in (lab for _, _, lab in HUMAN_CURVES):
        assert f"| {label} |" in md, label
    for _, label in SCALAR_LABELS:
        assert f"| {label} |" in md, label
    # every linked figure exists
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert len(links) >= 12
    for link in links:
        assert (run_dir / link).exists(), link


def test_html_has_the_tables_and_inline_figures(written):
    ht = written[1].read_text()
    assert ht.startswith("<!DOCTYPE html>") and ht.rstrip().endswith("</html>")
    assert ht.count("<table>") >= 6
    assert ht.count("data:image/png;base64,") >= 12


def test_claims_table_has_every_claim_with_a_verdict(run_dir):
    ga = analyse(load_run(run_dir), fine=False)
    cl = C.claims(ga)
    keys = [c.key for c in cl]
    for k in ("hip_knee_phase", "trunk_twice", "ankle_extensor", "antiphase", "u_follows_input",
              "convergence", "passive_knee", "three_peaks", "brake_propel", "ankle_torque"):
        assert k in keys
    assert len(set(keys)) == len(keys)
    for c in cl:
        assert c.verdict in (C.HOLDS, C.PARTLY, C.FAILS, C.NA)
        assert c.figure.startswith("Fig")
        assert c.measured and c.criterion
    by = {c.key: c for c in cl}
    # left-right antiphase is built into eq. 27 and the walk: it holds even in the transient
    assert by["antiphase"].verdict == C.HOLDS
    # the transient run cannot reach the 10 s needed for convergence to a limit cycle
    assert by["convergence"].verdict == C.NA


def test_verdict_of_compound_criteria():
    assert C._verdict([True, True]) == C.HOLDS
    assert C._verdict([True, False]) == C.PARTLY
    assert C._verdict([False, False]) == C.FAILS


def test_active_interval_on_a_periodic_profile():
    import numpy as np
    pct = np.arange(100, dtype=float)
    p = np.where((pct >= 80) | (pct < 20), 1.0, -1.0)      # active across the cycle's ends
    assert C.active_interval(p, pct) == (80.0, 19.0)


def test_markdown_table_escapes_pipes():
    t = R.Table(("a", "b"), [("x|y", "1")])
    assert "x\\|y" in t.md()
    assert "<td>x|y</td>" in t.html()


def test_mean_cycle_csv_is_the_reports_curves_in_the_human_files_layout(written, run_dir):
    """mean_cycle.csv (taga_mj.analysis.export): 101 rows, the human files' column names,
    the right side's curves those of the analysis the report shows, each side over its
    own strike-to-strike cycles."""
    import csv

    import numpy as np

    from taga_mj.analysis import export as X
    from taga_mj.analysis import human

    with open(run_dir / X.MEAN_CYCLE_FILE) as f:
        rows = list(csv.reader(f))
    head, data = rows[0], np.array(rows[1:], dtype=float)
    assert data.shape == (101, 1 + 4 * len(X.QUANTITIES))
    np.testing.assert_array_equal(data[:, 0], np.arange(101))
    # the human files' stems and units: the WBDS01 file's side columns, the group's mean/sd
    for stem, _, unit in X.QUANTITIES:
        for side in ("R", "L"):
            assert f"{stem}_{side}_mean_{unit}" in head and f"{stem}_{side}_sd_{unit}" in head
    with open(Path(human.__file__).parent.parent / "data" / human.WBDS01_FILE) as f:
        human_head = next(csv.reader(f))
    for stem, _, unit in X.QUANTITIES[:6] + X.QUANTITIES[9:]:
        assert f"{stem}_R_{unit}" in human_head, stem
    ga = analyse(load_run(run_dir), fine=False)
    col = {k: data[:, i] for i, k in enumerate(head)}
    np.testing.assert_allclose(col["knee_flex_R_mean_deg"], ga.profiles["knee_r"].mean,
                               rtol=1e-9)
    np.testing.assert_allclose(col["ankle_mom_R_sd_Nm_kg"], ga.profiles["moment_ankle_r"].sd,
                               rtol=1e-9, atol=1e-12)
    # the left side over its own cycles: at 0 % and 100 % the left hip's angle at the
    # left heel's strikes (from the first steady right cycle on), not at the right's
    from taga_mj.analysis.clinical import clinical_joint_angles

    run = load_run(run_dir)
    hip_l = clinical_joint_angles(run.theta, run.cfg)["hip_l"]
    s = ga.events.strike["l"]
    s = s[s >= ga.events.steady_cycles[0, 0]]
    assert len(s) >= 2
    at = np.interp(s, run.t, hip_l)
    assert col["hip_flex_L_mean_deg"][0] == pytest.approx(at[:-1].mean(), rel=1e-9)
    assert col["hip_flex_L_mean_deg"][100] == pytest.approx(at[1:].mean(), rel=1e-9)
    assert abs(col["hip_flex_L_mean_deg"][0] - ga.profiles["hip_l"].mean[0]) > 1.0


def test_gait_events_csv_lists_every_strike_and_toe_off(written, run_dir):
    import csv

    from taga_mj.analysis import export as X
    from taga_mj.analysis.cycles import run_events

    with open(run_dir / X.EVENTS_FILE) as f:
        rows = list(csv.DictReader(f))
    ev = run_events(load_run(run_dir))
    for side, s in (("R", "r"), ("L", "l")):
        strikes = [float(r["time_s"]) for r in rows if r["side"] == side
                   and r["event"] == "heel_strike"]
        assert strikes == pytest.approx(list(ev.strike[s]), abs=1e-9)
        offs = [float(r["time_s"]) for r in rows if r["side"] == side and r["event"] == "toe_off"]
        assert offs == pytest.approx(list(ev.toe_off[s]), abs=1e-9)
    t = [float(r["time_s"]) for r in rows]
    assert t == sorted(t)
    first_steady = ev.steady_cycles[0, 0]
    assert all((r["steady"] == "1") == (float(r["time_s"]) >= first_steady) for r in rows)


def test_a_configuration_with_terms_not_in_taga_says_so():
    """human-extended's report opens with the terms the paper does not have;
    the paper's model (every shipped configuration but human-extended) names none."""
    from taga_mj.config.load import load_config
    from taga_mj.media.report import added_terms
    assert added_terms(load_config("default")) == [] == added_terms(load_config("paper"))
    added = added_terms(load_config("human-extended"))
    assert any(a.startswith("extensions.k_stance_knee = ") for a in added)
    assert len(added) == 7 and not any(a.startswith("posture.") for a in added)
