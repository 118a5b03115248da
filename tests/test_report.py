"""The report (taga_mj.media.report) and the claims table (taga_mj.analysis.claims) on the stored
short walk and on synthetic tables."""

from __future__ import annotations

import re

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
