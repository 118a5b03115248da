"""The rhythm generator (taga_mj.model.neural.rhythm): eq. 4 and 8, the weights of J(b)-(c),
Q of eq. 27."""

from __future__ import annotations


import numpy as np
import pytest
from scipy.integrate import solve_ivp

from taga_mj.model.neural.rhythm import (NEURONS, OSCILLATORS, couplings, couplings_of,
                                         fixed_weights, neuron_rates, neuron_rates_of,
                                         time_constants)

N = NEURONS.index

#: The paper's numbering of the neurons (eq. 8, 27-29) against the names.
PAPER_NEURON = {
    1: "trunk_flex", 2: "trunk_ext", 3: "hip_flex_r", 4: "hip_ext_r", 5: "hip_flex_l",
    6: "hip_ext_l", 7: "knee_flex_r", 8: "knee_ext_r", 9: "knee_flex_l", 10: "knee_ext_l",
    11: "ankle_flex_r", 12: "ankle_ext_r", 13: "ankle_flex_l", 14: "ankle_ext_l",
}


def test_neuron_names_in_paper_order():
    assert len(NEURONS) == 14 == len(set(NEURONS))
    assert all(NEURONS[i - 1] == name for i, name in PAPER_NEURON.items())
    assert OSCILLATORS[0] == ("trunk_flex", "trunk_ext")
    assert all(f.replace("flex", "ext") == e for f, e in OSCILLATORS)


def test_time_constants_list_J_b(cfg):
    tau, tau_p = time_constants(cfg.oscillator)
    for name in NEURONS:
        trunk = name.startswith("trunk")
        assert tau[N(name)] == (1 / 32 if trunk else 1 / 18)
        assert tau_p[N(name)] == (1 / 2.656 if trunk else 1 / 1.494)  # reading tau_limb_line


def test_fixed_weights_list_J_b_c(cfg):
    W = fixed_weights(cfg.oscillator, cfg.connections)
    expected = np.zeros((14, 14))

    def put(to, frm, w):
        expected[N(to), N(frm)] = w

    for side in ("", "_r", "_l"):
        for joint in (("trunk",) if side == "" else ("hip", "knee", "ankle")):
            put(f"{joint}_flex{side}", f"{joint}_ext{side}", -2.0)
            put(f"{joint}_ext{side}", f"{joint}_flex{side}", -2.0)
    for joint, w in (("hip", -1.0), ("knee", -1.0), ("ankle", -0.2)):
        for role in ("flex", "ext"):
            put(f"{joint}_{role}_r", f"{joint}_{role}_l", w)
            put(f"{joint}_{role}_l", f"{joint}_{role}_r", w)
    # w0_24 = w0_26 = 1.0: from the hip extensors (4, 6) to the trunk extensor (2)
    put("trunk_ext", "hip_ext_r", 1.0)
    put("trunk_ext", "hip_ext_l", 1.0)
    assert np.array_equal(W, expected)
    assert W[N(PAPER_NEURON[2]), N(PAPER_NEURON[4])] == 1.0   # literally w0_24
    assert W[N(PAPER_NEURON[4]), N(PAPER_NEURON[2])] == 0.0   # and not w0_42


def test_weights_act_from_j_to_i(cfg):
    """Only the right hip extensor fires: the trunk extensor is excited by it (w0_24),
    the hip extensor feels nothing from the silent trunk extensor."""
    W = fixed_weights(cfg.oscillator, cfg.connections)
    tau, tau_p = time_constants(cfg.oscillator)
    u = np.full(14, -1.0)
    u[N("hip_ext_r")] = 2.0
    v = np.zeros(14)
    du, dv = np.full(14, np.nan), np.full(14, np.nan)
    neuron_rates(u, v, np.zeros(14), W, tau, tau_p, 2.5, 6.0, du, dv)
    base = (1.0 + 6.0) / tau    # -u + u0 for a neuron that receives nothing
    assert du[N("trunk_ext")] == pytest.approx(base[N("trunk_ext")] + 2.0 / tau[N("trunk_ext")])
    assert du[N("trunk_flex")] == pytest.approx(base[N("trunk_flex")])
    assert du[N("hip_flex_r")] == pytest.approx(base[N("hip_flex_r")] - 2.0 * 2.0 / tau[N("hip_flex_r")])
    assert du[N("hip_ext_l")] == pytest.approx(base[N("hip_ext_l")] - 1.0 * 2.0 / tau[N("hip_ext_l")])
    assert du[N("hip_ext_r")] == pytest.approx((-2.0 + 6.0) / tau[N("hip_ext_r")])
    assert dv[N("hip_ext_r")] == pytest.approx(2.0 / tau_p[N("hip_ext_r")])
    assert dv[N("trunk_ext")] == 0.0


def test_eq8_hand_case():
    """One neuron of eq. 8 with every term present, computed by hand."""
    W = np.array([[0.0, -2.0], [-2.0, 0.0]])
    u, v = np.array([0.7, 1.5]), np.array([0.4, -0.3])
    inputs = np.array([0.25, -0.5])
    tau, tau_p = np.array([0.1, 0.2]), np.array([1.0, 2.0])
    du, dv = np.full(2, np.nan), np.full(2, np.nan)
    neuron_rates(u, v, inputs, W, tau, tau_p, 2.5, 6.0, du, dv)
    # the convenience wrapper gives the same numbers
    du2, dv2 = neuron_rates_of(u, v, inputs, W, tau, tau_p, 2.5, 6.0)
    assert np.array_equal(du2, du) and np.array_equal(dv2, dv)
    # tau du = -u - beta f(v) + w f(u_other) + u0 + Q + S
    assert du[0] == pytest.approx((-0.7 - 2.5 * 0.4 - 2.0 * 1.5 + 6.0 + 0.25) / 0.1)
    assert du[1] == pytest.approx((-1.5 - 2.5 * 0.0 - 2.0 * 0.7 + 6.0 - 0.5) / 0.2)
    # tau' dv = -v + f(u)   (reading adaptation)
    assert dv[0] == pytest.approx((-0.4 + 0.7) / 1.0)
    assert dv[1] == pytest.approx((0.3 + 1.5) / 2.0)


# -- a lone oscillator (eq. 4) -------------------------------------------------------------

def _rk4_oscillators(a: np.ndarray, tau: float, tau_p: float, beta: float, u0: float,
                     t_end: float, dt: float = 0.00025):
    """K independent two-neuron oscillators (inhibition a_k) integrated together through
    taga_mj.model.neural.rhythm.neuron_rates by classical RK4 at the controller's 0.25 ms step,
    from u = (1, -1), v = 1. Returns t (n,) and u (n, 2K)."""
    K = len(a)
    W = np.zeros((2 * K, 2 * K))
    for k, ak in enumerate(a):
        W[2 * k, 2 * k + 1] = W[2 * k + 1, 2 * k] = -ak
    taus, taups, zero = np.full(2 * K, tau), np.full(2 * K, tau_p), np.zeros(2 * K)
    u, v = np.tile([1.0, -1.0], K), np.ones(2 * K)
    n = int(round(t_end / dt))
    out = np.empty((n + 1, 2 * K))
    out[0] = u

    def F(u, v):
        return neuron_rates_of(u, v, zero, W, taus, taups, beta, u0)

    for i in range(n):
        k1u, k1v = F(u, v)
        k2u, k2v = F(u + dt / 2 * k1u, v + dt / 2 * k1v)
        k3u, k3v = F(u + dt / 2 * k2u, v + dt / 2 * k2v)
        k4u, k4v = F(u + dt * k3u, v + dt * k3v)
        u = u + dt / 6 * (k1u + 2 * k2u + 2 * k3u + k4u)
        v = v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        out[i + 1] = u
    return np.arange(n + 1) * dt, out


def _eq4_period(a: float, tau: float, tau_p: float, beta: float, u0: float) -> float:
    """Period of eq. 4 (with reading adaptation's tau'), written out here independently and
    solved by solve_ivp at rtol 1e-10; crossings of u1 = u2 located by events."""
    def rhs(t, y):
        u1, u2, v1, v2 = y
        return [(-u1 - beta * max(v1, 0.0) - a * max(u2, 0.0) + u0) / tau,
                (-u2 - beta * max(v2, 0.0) - a * max(u1, 0.0) + u0) / tau,
                (-v1 + max(u1, 0.0)) / tau_p,
                (-v2 + max(u2, 0.0)) / tau_p]

    def cross(t, y):
        return y[0] - y[1]
    cross.direction = 1.0
    sol = solve_ivp(rhs, (0.0, 12.0), [1.0, -1.0, 1.0, 1.0], method="DOP853",
                    rtol=1e-10, atol=1e-12, events=cross)
    tc = sol.t_events[0]
    tc = tc[tc > 6.0]          # past the transient
    return float(np.mean(np.diff(tc)))


def _rk4_period(t: np.ndarray, d: np.ndarray) -> float:
    """Mean period from the upward zero crossings of d (linear interpolation)."""
    i = np.nonzero((d[:-1] < 0) & (d[1:] >= 0))[0]
    tc = t[i] - d[i] * (t[i + 1] - t[i]) / (d[i + 1] - d[i])
    tc = tc[tc > 6.0]
    return float(np.mean(np.diff(tc)))


@pytest.mark.parametrize("which", ["trunk", "limb"])
def test_lone_oscillator_period_matches_solve_ivp(cfg, which):
    o = cfg.oscillator
    tau, tau_p = (o.tau_trunk, o.tau_prime_trunk) if which == "trunk" else (o.tau_limb, o.tau_prime_limb)
    a = np.array([-o.w_flex_ext, 1.5, 3.0])
    t, u = _rk4_oscillators(a, tau, tau_p, o.beta, o.u0, 12.0)
    for k, ak in enumerate(a):
        ref = _eq4_period(float(ak), tau, tau_p, o.beta, o.u0)
        ours = _rk4_period(t, u[:, 2 * k] - u[:, 2 * k + 1])
        assert ours == pytest.approx(ref, rel=1e-5), (which, ak)
    # the paper's limb oscillator runs near the pendulum frequency of a leg (section 4.6)
    if which == "limb":
        assert 0.7 < _eq4_period(2.0, tau, tau_p, o.beta, o.u0) < 1.5


def test_lone_oscillator_oscillates_only_inside_matsuoka_region(cfg):
    """Matsuoka (1985), two neurons with mutual inhibition a: the state with both
    neurons active loses stability when a > 1 + tau/tau' (the trace of the
    antisymmetric mode's Jacobian, ((a - 1)/tau - 1/tau'), turns positive) and a
    winner-take-all state (one neuron silent) exists and is stable when a > 1 + beta.
    So the oscillator oscillates for 1 + tau/tau' < a < 1 + beta, here 1.083 < a < 3.5."""
    o = cfg.oscillator
    tau, tau_p, beta = o.tau_limb, o.tau_prime_limb, o.beta
    lower, upper = 1.0 + tau / tau_p, 1.0 + beta
    a = np.array([0.5 * lower, 0.85 * lower, 1.2 * lower, 2.0, 0.5 * (lower + upper),
                  0.95 * upper, 1.06 * upper, 1.5 * upper])
    t, u = _rk4_oscillators(a, tau, tau_p, beta, o.u0, 10.0)
    late = t > 8.0
    for k, ak in enumerate(a):
        u1, u2 = u[late, 2 * k], u[late, 2 * k + 1]
        swing = np.std(u1 - u2)
        if lower < ak < upper:
            assert swing > 1.0, ak
            # both neurons take turns firing
            assert (u1 > 0).any() and (u2 > 0).any() and (u1 <= 0).any() and (u2 <= 0).any()
        else:
            assert swing < 1e-3, ak
            if ak > upper:   # one neuron wins and silences the other
                assert min(u1[-1], u2[-1]) < 0 < max(u1[-1], u2[-1])
            else:            # both settle at the symmetric equilibrium u0 / (1 + beta + a)
                assert u1[-1] == pytest.approx(o.u0 / (1 + beta + ak), abs=1e-3)


# -- eq. 27 --------------------------------------------------------------------------------

# Eq. 27 re-read by hand state by state, in the compact form of eq. 6: for each global
# state k, the inputs Q_i = sum_j w^k_ij f(u_j) that it switches on, written for the
# trunk and the right limb (the left follows by the mirror test in test_ctrl_controller.py).
# Entries: {state: {receiving neuron: [(sending neuron, "w1" | "w2", sign), ...]}}.
EQ6_BY_STATE = {
    1: {3: [(8, "w1", -1), (11, "w1", -1)], 7: [(4, "w2", -1), (11, "w1", -1)],
        11: [(4, "w2", +1), (8, "w1", +1)]},
    2: {1: [(4, "w1", +1)], 3: [(8, "w1", -1), (11, "w1", -1)],
        7: [(4, "w2", -1), (11, "w1", -1)], 11: [(4, "w2", +1), (8, "w1", +1)]},
    3: {2: [(3, "w1", +1)], 3: [(8, "w1", +1), (12, "w1", +1)],
        7: [(3, "w2", -1), (12, "w1", -1)], 11: [(3, "w2", -1), (8, "w1", -1)]},
    4: {3: [(7, "w1", +1), (12, "w1", +1)], 7: [(3, "w2", +1), (12, "w1", +1)],
        11: [(3, "w2", -1), (7, "w1", -1)]},
    5: {1: [(6, "w1", +1)], 3: [(7, "w1", +1), (11, "w1", +1)],
        7: [(3, "w2", +1), (11, "w1", +1)], 11: [(3, "w2", +1), (7, "w1", +1)]},
    6: {2: [(5, "w1", +1)], 3: [(7, "w1", -1), (12, "w1", -1)],
        7: [(4, "w2", +1), (12, "w1", +1)], 11: [(4, "w2", -1), (7, "w1", -1)]},
}


def test_Q_matches_eq6_reading_state_by_state(cfg):
    w = {"w1": cfg.connections.w1, "w2": cfg.connections.w2}
    rng = np.random.default_rng(27)
    for _ in range(50):
        s_g = rng.uniform(0, 1, 6)
        fu = np.maximum(rng.normal(0.5, 1.0, 14), 0.0)
        Q = np.full(14, np.nan)
        couplings(s_g, fu, w["w1"], w["w2"], Q)
        expected = {1: 0.0, 2: 0.0, 3: 0.0, 7: 0.0, 11: 0.0}
        for k, rows in EQ6_BY_STATE.items():
            for i, terms in rows.items():
                expected[i] += s_g[k - 1] * sum(sgn * w[ws] * fu[j - 1] for j, ws, sgn in terms)
        for i, e in expected.items():
            assert Q[N(PAPER_NEURON[i])] == pytest.approx(e, abs=1e-14), i
        # Q_4 = -Q_3, Q_8 = -Q_7, Q_12 = -Q_11 (and on the left); Q_2 is not -Q_1
        for flex, ext in OSCILLATORS[1:]:
            assert Q[N(ext)] == -Q[N(flex)]


def test_Q_hand_case(cfg):
    """s_g2 = 1 (right single support, early): Q_1 = w1 f(u4); Q_3 = -w1 (f(u8) + f(u11))."""
    fu = np.zeros(14)
    fu[N("hip_ext_r")] = 2.0
    fu[N("knee_ext_r")] = 3.0
    fu[N("ankle_flex_r")] = 5.0
    Q = np.full(14, np.nan)
    couplings((0.0, 1.0, 0.0, 0.0, 0.0, 0.0), fu, 0.1, 0.2, Q)
    assert Q[N("trunk_flex")] == pytest.approx(0.2)
    assert Q[N("trunk_ext")] == 0.0
    assert Q[N("hip_flex_r")] == pytest.approx(-0.8)
    assert Q[N("hip_ext_r")] == pytest.approx(0.8)
    assert Q[N("knee_flex_r")] == pytest.approx(-0.2 * 2.0 - 0.1 * 5.0)
    assert Q[N("ankle_flex_r")] == pytest.approx(0.2 * 2.0 + 0.1 * 3.0)
    # the left-limb neurons that s_g2 couples to (5, 9, 13) are silent here
    assert Q[N("hip_flex_l")] == 0.0 and Q[N("knee_flex_l")] == 0.0
    assert np.array_equal(couplings_of([0] * 6, [1.0] * 14, 0.1, 0.2), np.zeros(14))
