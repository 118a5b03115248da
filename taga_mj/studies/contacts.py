"""The gait on eq. 11's contact beside the gait on the MJCF's own contact
(``taga-mj compare-engines --gait SECONDS``; ``scripts/compare_contacts.py``).

Two walks from list K on the default scheme: a configuration on the paper's contact (eq.
11 and eq. 12 as forces) and one on MuJoCo's own contact and joint limits (``--contact
mujoco``), by default the default configuration on both, each written as ``taga-mj walk``
writes a run (OUT/paper, OUT/mujoco) and analysed as ``taga-mj report`` does (steady
cycles after the transient, GRF peaks from 0.25 ms cycles): the scalar metrics, the GRF
peaks, the RMS difference between the two gaits' mean joint-angle cycles, and each
gait's RMS and r against the human group mean (Fukuchi et al. 2018).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from ..analysis.comparison import human_comparison
from ..analysis.cycles import rms_difference
from ..analysis.gait_analysis import analyse
from ..analysis.run import load_run, write_run
from ..config.load import load_config
from ..model.neural.controller import NeuralController
from ..sim.engines.factory import Scheme
from ..sim.simulate import simulate

#: The contacts compared, in the table's order.
CONTACTS = ("paper", "mujoco")
SCALARS = (("speed_mps", "speed [m/s]"), ("cycle_period_s", "cycle period [s]"),
           ("cadence_steps_per_min", "cadence [steps/min]"), ("stride_length_m", "stride [m]"),
           ("stance_fraction", "stance [cycle]"), ("double_support_fraction",
                                                   "double support [cycle]"))
ANGLES = (("hip_r", "hip flexion"), ("knee_r", "knee flexion"), ("ankle_r", "ankle dorsiflexion"))


def compare(out: str | Path, configs: tuple[str, str] = ("default", "default"),
            duration: float = 60.0, say=print) -> dict[str, Any]:
    """Walk ``configs`` (on eq. 11's contact, on MuJoCo's) ``duration`` s each into OUT/paper
    and OUT/mujoco; returns the comparison (see the module notes)."""
    out = Path(out)
    t0 = time.perf_counter()
    ga = {}
    runs: dict[str, Any] = {}
    for contact, name in zip(CONTACTS, configs):
        cfg = load_config(name)
        scheme = Scheme(contact=contact)
        res = simulate(scheme.make_engine(cfg), NeuralController(cfg), duration)
        if res.status != "completed":
            raise RuntimeError(f"{name} on the {contact} contact: {res.status}, {res.message}")
        write_run(out / contact, res, cfg)
        ga[contact] = analyse(load_run(out / contact))
        runs[contact] = {"config": name, "dir": str(out / contact), "scheme": scheme.words()}
        say(f"compare: {name} on the {contact} contact walked {duration:g} s")
    result: dict[str, Any] = {"runs": runs, "duration_s": duration, "scalars": {},
                              "grf_peaks": {}}
    for key, _ in SCALARS:
        result["scalars"][key] = {c: float(ga[c].scalars[key]) for c in CONTACTS}
    for key in ga["paper"].peaks:
        result["grf_peaks"][key] = {c: float(ga[c].peaks[key]) for c in CONTACTS}
    result["angle_rms_between_deg"] = {
        key: rms_difference(ga["paper"].profiles[key].mean, ga["mujoco"].profiles[key].mean)
        for key, _ in ANGLES}
    result["human"] = {c: {r.label: {"rms": r.rms, "r": r.r, "unit": r.unit}
                           for r in human_comparison(ga[c])} for c in CONTACTS}
    result["wall_s"] = time.perf_counter() - t0
    return result


def markdown(result: dict[str, Any]) -> str:
    """The comparison as a markdown table."""
    names = [result["runs"][c]["config"] for c in CONTACTS]
    lines = [f"| metric | paper contact (`{names[0]}`) | MuJoCo contact (`{names[1]}`) |",
             "|---|---|---|"]
    for key, label in SCALARS:
        v = result["scalars"][key]
        lines.append(f"| {label} | {v['paper']:.4g} | {v['mujoco']:.4g} |")
    for key, v in result["grf_peaks"].items():
        unit = "% cycle" if key.endswith("_pct") else "BW"
        lines.append(f"| GRF {key} [{unit}] | {v['paper']:.4g} | {v['mujoco']:.4g} |")
    for key, label in ANGLES:
        lines.append(f"| {label}: RMS between the two gaits [deg] | "
                     f"{result['angle_rms_between_deg'][key]:.1f} (the two mean curves) | |")
    hp, hm = result["human"]["paper"], result["human"]["mujoco"]
    for label in hp:
        lines.append(f"| {label} vs human: RMS [{hp[label]['unit']}] / r | "
                     f"{hp[label]['rms']:.3g} / {hp[label]['r']:.2f} | "
                     f"{hm[label]['rms']:.3g} / {hm[label]['r']:.2f} |")
    return "\n".join(lines) + "\n"
