"""Where an explicit step's stability limit comes from: the closed loop's Jacobian along
the default's limit cycle.

  python scripts/stiffness.py [--out docs/data/numerics/stiffness.json] [--every 0.02] [--settle 10]
      [--orders]

The default walks ``--settle`` s on MuJoCo coupled (the fixed step), then one cycle is
sampled every ``--every`` s. At each sample, the right-hand side of the coupled scheme
(qpos, qvel and the 28 neuron states -> their rates, the latches held as they are) is
differentiated by forward differences, and its eigenvalues found. Printed and written:
the most negative real part, the body's and the neurons' blocks alone, the engaged heel
and toe points, and the degrees of freedom that carry the stiffest mode (its
eigenvector's largest components); and the longest stable step of classical RK4 (its
real stability interval 2.785) and of the Bogacki-Shampine pair (2.512) at the largest
|lambda|. ``--orders``: also the evaluations of the right-hand side per simulated ms that
``scipy.integrate.solve_ivp``'s explicit pairs of order 3, 5 and 8 (RK23, RK45, DOP853) take
at rtol 1e-5, atol 1e-7 over six 4 ms windows 0.09 s apart (the latches held over each):
whether a higher order would buy longer steps.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from taga_mj.config.load import load_config
from taga_mj.model.body import segments as B
from taga_mj.model.neural.controller import NeuralController
from taga_mj.sim.engines.factory import Scheme
from taga_mj.sim.simulate import simulate

RK4_INTERVAL, BS3_INTERVAL = 2.785, 2.512


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="docs/data/numerics/stiffness.json")
    ap.add_argument("--every", type=float, default=0.02)
    ap.add_argument("--settle", type=float, default=10.0)
    ap.add_argument("--orders", action="store_true")
    a = ap.parse_args(argv)
    cfg = load_config("default")
    eng = Scheme(mode="coupled").make_engine(cfg)
    ctl = NeuralController(cfg)
    st = simulate(eng, ctl, a.settle).final
    co = eng.coords
    names = [eng.model.joint(eng.model.dof_jntid[i]).name for i in range(eng.model.nv)]
    n = eng.model.nv

    def f(y, t, latch):
        q, qd = co.to_inertial(y[:n], y[n:2 * n])
        out = eng.evaluate(t, q, qd, y[2 * n:], latch, ctl)
        return np.concatenate([y[n:2 * n], out["qacc"], out["dc"]])

    rows = []
    for _ in range(int(round(1.1 / a.every))):
        st = simulate(eng, ctl, a.every, state=st, record_dt=a.every).final
        qpos, qvel = co.from_inertial(st.q, st.qd)
        y0 = np.concatenate([qpos, qvel, st.c])
        f0 = f(y0, st.t, st.latch)
        J = np.empty((y0.size, y0.size))
        for i in range(y0.size):
            e = 1e-7 * max(1.0, abs(y0[i]))
            y = y0.copy()
            y[i] += e
            J[:, i] = (f(y, st.t, st.latch) - f0) / e
        lam, vec = np.linalg.eig(J)
        k = int(np.argmin(lam.real))
        v = np.abs(vec[:2 * n, k])
        top = [names[i % n] + (" rate" if i >= n else "") for i in np.argsort(v)[::-1][:3]]
        row = {"t": st.t, "engaged": [B.CONTACTS[i] for i in range(4) if st.latch.engaged[i]],
               "lambda_min": [float(lam[k].real), float(lam[k].imag)],
               "body_min_real": float(np.linalg.eigvals(J[:2 * n, :2 * n]).real.min()),
               "neurons_min_real": float(np.linalg.eigvals(J[2 * n:, 2 * n:]).real.min()),
               "stiffest_mode_dofs": top}
        rows.append(row)
        print(f"t {st.t:6.2f}  engaged {','.join(row['engaged']) or '-':24s} "
              f"lambda {lam[k].real:8.0f}{lam[k].imag:+.0f}j  body {row['body_min_real']:8.0f}"
              f"  neurons {row['neurons_min_real']:7.1f}  mode: {', '.join(top)}", flush=True)
    worst = max(abs(complex(*r["lambda_min"])) for r in rows)
    out = {"config": "default", "scheme": "coupled", "every_s": a.every, "rows": rows,
           "max_abs_lambda": worst, "rk4_stable_step_ms": 1e3 * RK4_INTERVAL / worst,
           "bs3_stable_step_ms": 1e3 * BS3_INTERVAL / worst}
    print(f"largest |lambda| {worst:.0f} 1/s: classical RK4 stable to "
          f"{out['rk4_stable_step_ms']:.2f} ms, Bogacki-Shampine to "
          f"{out['bs3_stable_step_ms']:.2f} ms")
    if a.orders:
        out["orders"] = _orders(eng, ctl, st, f)
    p = Path(a.out)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps(out, indent=1))
    return 0


def _orders(eng, ctl, st, f, window=0.004, gap=0.09, n=6):
    """solve_ivp's evaluations per simulated ms, by method, over ``n`` windows."""
    from scipy.integrate import solve_ivp
    co = eng.coords
    rows = []
    for _ in range(n):
        st = simulate(eng, ctl, gap, state=st, record_dt=gap).final
        y0 = np.concatenate([*co.from_inertial(st.q, st.qd), st.c])
        row = {"t": st.t}
        for meth in ("RK23", "RK45", "DOP853"):
            r = solve_ivp(lambda t, y: f(y, t, st.latch), (st.t, st.t + window), y0,
                          method=meth, rtol=1e-5, atol=1e-7)
            row[meth] = r.nfev / (window * 1e3)
        rows.append(row)
        print(f"t {st.t:6.2f}  evaluations per ms: " + ", ".join(
            f"{k} {row[k]:.1f}" for k in ("RK23", "RK45", "DOP853")), flush=True)
    return rows


if __name__ == "__main__":
    sys.exit(main())
