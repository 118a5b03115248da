"""Range the 12 pairs of p_i3 = 8000 (located) on a copy of the scorecard run folder:
the README's "Ranged afterwards" paragraph. Run after taga-mj experiment scorecard."""

from pathlib import Path
from taga_mj.studies import scorecard as S
PAIRS = ('l_f1 0.08 -> 0.07, p_i3 800.0 -> 8000.0', 'm_f 1.0 -> 1.1, p_i3 800.0 -> 8000.0',
         'p_12 3.0 -> 0.0, p_i3 800.0 -> 8000.0', 'p_18 7.0 -> 8.0, p_i3 800.0 -> 8000.0',
         'p_i3 800.0 -> 8000.0, p_12 3.0 -> 0.30', 'p_i3 800.0 -> 8000.0, q_7 0.1 -> 1.1',
         'p_i3 800.0 -> 8000.0, w_1 0.1 -> 0.0', 'thetadot_2 0.0 -> 1.0, p_i3 800.0 -> 8000.0',
         'u_14 -1.0 -> -11.0, p_i3 800.0 -> 8000.0', 'u_7 1.0 -> -1.0, p_i3 800.0 -> 8000.0',
         'u_10 1.0 -> 11.0, p_i3 800.0 -> 8000.0', 'p_i3 800.0 -> 8000.0, q_7 0.1 -> 1.0')
if __name__ == "__main__":
    out = Path("renders/experiments/scorecard-pairs")
    import shutil
    if not out.exists():
        shutil.copytree("renders/experiments/scorecard", out)
    res = S.run(out, jobs=2, resume=True, ranged=S.EXTRA_RANGED + PAIRS)
    from taga_mj.files import save_json, write_text
    save_json(out / "scorecard.json", res)
    write_text(out / "scorecard.md", S.markdown(res) + "\n")
    print(S.summary_markdown(res, top=20))
