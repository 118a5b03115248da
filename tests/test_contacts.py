"""The gait on eq. 11's contact beside the gait on MuJoCo's own (taga_mj.studies.contacts):
the default walks the same gait on both, and the comparison reads each gait from its run."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from taga_mj.cli import main
from taga_mj.studies import contacts


@pytest.fixture(scope="module")
def compared(tmp_path_factory):
    return contacts.compare(tmp_path_factory.mktemp("gaits"), duration=8.0, say=lambda s: None)


def test_the_default_walks_the_same_gait_on_both_contacts(compared):
    v = compared["scalars"]["speed_mps"]
    assert 0.9 < v["paper"] < 1.05 and abs(v["mujoco"] / v["paper"] - 1.0) < 0.02
    T = compared["scalars"]["cycle_period_s"]
    assert abs(T["mujoco"] / T["paper"] - 1.0) < 0.02
    rms = compared["angle_rms_between_deg"]
    assert set(rms) == {"hip_r", "knee_r", "ankle_r"} and max(rms.values()) < 6.0
    assert min(rms.values()) > 0.0                   # two gaits, not one run read twice


def test_the_comparison_is_a_table_of_both_runs(compared):
    text = contacts.markdown(compared)
    assert text.startswith("| metric | paper contact (`default`) | MuJoCo contact (`default`) |")
    assert "| speed [m/s] |" in text and "first_peak" in text
    for c in contacts.CONTACTS:                      # each gait read from its own run
        run = Path(compared["runs"][c]["dir"])
        assert (run / "metrics.json").exists() and (run / "trajectory.npz").exists()
        assert json.loads((run / "metrics.json").read_text())["contact"] == c


def test_compare_engines_refuses_a_negative_gait(tmp_path, capsys):
    assert main(["compare-engines", "--gait", "-1", "--out", str(tmp_path / "x")]) == 2
    assert "--gait -1" in capsys.readouterr().err
