"""The error-controlled step (``sim.step = "adaptive"``): the loop of
:mod:`taga_mj.sim.loop` with a step of varying length.

The method is the Bogacki-Shampine 3(2) pair (:data:`taga_mj.sim.loop.BS3_A`), one step
over the body's coordinates and the controller's state together, in the scheme's own
coordinates (MuJoCo's qpos, qvel for the coupled scheme; q, qd of eq. 16-18 for the
reference engine, projected by eq. 19 after each step). A step is accepted when its
error estimate, each component over ``atol + rtol max(|y0|, |y1|)``, is at most 1 in
the largest of them; otherwise it is taken again from its start, ``0.9 err^(-1/3)`` as
long (at least a fifth), its first stage kept. After an accepted step the next length is
Gustafsson's PI controller's, ``0.9 err^-(K_I + K_P) err_prev^K_P`` times this one (at
most 5 times), at most ``h_max``. On the coupled scheme the fourth stage, at the step's
end, is the next step's first (first same as last).

Where the step stops:

* at every switch of :mod:`taga_mj.sim.switching`: a step whose end holds a function in
  another region than its start is searched from its start as the fixed step's
  (:func:`taga_mj.sim.loop.step_located`), to the first crossing only; the switch is
  applied there and the next step starts there, with the new right-hand side;
* at every scheduled time (a pulse's onset or end, a knot of a u0 course) and every
  parameter change, landed on exactly;
* at every record time (``every`` steps of ``dt`` on the run's grid, and the end of a
  chunk): the records are the state there, not an interpolation.

So the explicit method's stability limit (eq. 11's damper on a light foot, eq. 12's
limit dampers) is found by the error control itself: a step past it has a growing
error estimate and is rejected. The fall check follows every step.

Outcomes on it are a numerical scheme's, validated against the fixed step
(``scripts/adaptive_validation.py``; docs/numerics.md, "The error-controlled step"), not
the paper's. The defaults (rtol 1e-5, atol 1e-7) are that validation's.
"""

from __future__ import annotations

import numpy as np

from ..jit import inline_kernel, kernel
from ..model.neural.controller import Work
from .loop import (COUPLED, EVENTS_FULL, MAX_LOCATED, NEURAL, RUNNING, DIVERGED, CHANGE_T,
                   LoopIO, LoopState, Model, Schedule, Scratch, apply_changes, copy_into,
                   evaluate, evaluate_once, fall_code, located_start, located_values,
                   next_time_event, scheme_step, step_error, step_located, append_record,
                   C_CHANGES, C_EVENTS, C_RECORDS, C_STEPS, K_OFFSET, K_ORIGIN, K_T)
from .switching import earliest_change

#: A step this short is accepted whatever its error (the state then diverges, or the
#: error control recovers); Scratch.ad_stats counts them.
H_MIN = 1e-9
#: The step-length controller: safety factor, and the bounds of one change.
SAFETY, GROW_MAX, SHRINK_MAX = 0.9, 5.0, 0.2
#: The exponent of a rejected step's error: 1 / (order of the lower method + 1); and
#: Gustafsson's PI gains for an accepted one (0.3 / 3 and 0.4 / 3; Hairer and Wanner,
#: Solving ODEs II, section IV.2), with the error floored at ERR_FLOOR.
EXPONENT = 1.0 / 3.0
K_I, K_P = 0.1, 0.4 / 3.0
ERR_FLOOR = 1e-4

#: Adaptive step counters (Scratch.ad_stats).
AD_ACCEPTED, AD_REJECTED, AD_AT_MIN = 0, 1, 2


@inline_kernel
def scheme_error(h: float, state: LoopState, m: Model, s: Scratch) -> float:
    """The error of the step just taken from (s.q_s, s.qd_s, s.c_s) (:func:`taga_mj.sim.loop.
    step_error` of positions, velocities and controller state, the largest)."""
    q, qd, c, engaged, x_rest, P = state
    if m.num.scheme == COUPLED:
        err = step_error(s.x0, m.mj.qpos, s.kx, h, m.num.rtol, m.num.atol)
        err = max(err, step_error(s.v0, m.mj.qvel, s.kv, h, m.num.rtol, m.num.atol))
    else:                       # the reference engine: q, qd before eq. 19's projection
        err = step_error(s.q_s, q, s.kx, h, m.num.rtol, m.num.atol)
        err = max(err, step_error(s.qd_s, s.qd, s.kv, h, m.num.rtol, m.num.atol))
    if m.n_c > 0:
        err = max(err, step_error(s.c_s, c, s.kc, h, m.num.rtol, m.num.atol))
    return err


@inline_kernel
def next_change(t: float, t_stop: float, count: np.ndarray, sched: Schedule) -> float:
    """The next parameter change's time if it falls inside (t, t_stop), else t_stop."""
    k = count[C_CHANGES]
    if k < sched.changes.shape[0]:
        tc = sched.changes[k, CHANGE_T]
        if t < tc < t_stop:
            return tc
    return t_stop


@kernel
def take_step(t: float, t_stop: float, state: LoopState, m: Model,
              sched: Schedule, s: Scratch, w: Work) -> float:
    """One accepted step from t (its stage-1 evaluation in s, w, s.kc[0]) of the length
    s.ad[0] proposes, or to t_stop when that is nearer; rejected tries are taken again
    from the start (kept in s.q_s, s.qd_s, s.c_s). Returns the step's length, sets
    s.ad[0] to the next one's."""
    q, qd, c, engaged, x_rest, P = state
    want = s.ad[0] if s.ad[0] > 0.0 else m.num.dt
    if want > m.num.h_max:
        want = m.num.h_max
    h = want
    landing = t + h >= t_stop
    if landing:
        h = t_stop - t
    copy_into(q, s.q_s)
    copy_into(qd, s.qd_s)
    copy_into(c, s.c_s)
    while True:
        scheme_step(t, h, state, m, sched, s, w)
        err = scheme_error(h, state, m, s)
        if err <= 1.0:
            break
        if h <= H_MIN:
            s.ad_stats[AD_AT_MIN] += 1
            break
        s.ad_stats[AD_REJECTED] += 1
        f = SAFETY * err ** -EXPONENT if err < np.inf else SHRINK_MAX
        h *= max(SHRINK_MAX, f)
        if h < H_MIN:
            h = H_MIN
        landing = False
        copy_into(s.q_s, q)
        copy_into(s.qd_s, qd)
        copy_into(s.c_s, c)
        # stage 1 is the start's, whatever the length: its rates are kept (s.kc[0], and
        # s.kx[0], s.kv[0]), so the start is not evaluated again
        s.k0_ok[0] = True
    s.ad_stats[AD_ACCEPTED] += 1
    # the next length: Gustafsson's PI controller (err^-(K_I + K_P) err_prev^K_P), which
    # keeps a step held at the explicit method's stability limit from being rejected
    # every other time as the plain controller's err^(-1/3) is
    e = max(err, ERR_FLOOR)
    e_prev = s.ad[1] if s.ad[1] > 0.0 else e
    grow = min(GROW_MAX, SAFETY * e ** -(K_I + K_P) * e_prev ** K_P)
    s.ad[1] = e
    nxt = h * grow
    if landing and nxt < want:          # a step cut short to land keeps the length wanted
        nxt = want
    s.ad[0] = min(nxt, m.num.h_max)
    return t_stop - t if landing else h


@kernel
def run_adaptive(n_end: int, state: LoopState, m: Model, sched: Schedule, s: Scratch, w: Work,
                 io: LoopIO) -> int:
    """:func:`taga_mj.sim.loop.run_steps` with the error-controlled step: the same
    arguments, clock and counters (count[C_STEPS] counts steps of ``m.num.dt`` on the run's
    grid, reached at each record time and at n_end), the same return codes. Between two
    record times it takes steps of its own length (:func:`take_step`), each stopped at the
    first switch inside it. A return before a record interval's end (a fall, a full event
    buffer) leaves s.mid set; the next call goes on from clock[K_T]."""
    clock, count, rec, events, every = io.clock, io.count, io.rec, io.events, io.every
    q, qd, c, engaged, x_rest, P = state
    neural = m.ctrl_kind == NEURAL
    dc = s.kc[0]
    g0, g1 = s.sw[0], s.sw[1]
    t = clock[K_T]
    s.kin_ok[0] = False         # s.k0_ok is the caller's (Runner.advance: kept only when the
    apply_changes(t, count, sched, P, w)     # call goes on from the state last returned)
    evaluate_once(t, state, m, sched, s, w, dc)
    located_start(t, state, m, sched, s, w, io, False)
    while True:
        i = count[C_STEPS]
        if not s.mid[0]:
            if i >= n_end:
                return RUNNING
            if i % every == 0 and count[C_RECORDS] < rec.shape[0]:
                append_record(io, t, state, dc, s, w, neural)
        target = min(n_end, (i // every + 1) * every)
        t_target = clock[K_ORIGIN] + (target + clock[K_OFFSET]) * m.num.dt
        s.mid[0] = True
        t_stop = next_change(t, next_time_event(t, t_target, sched), count, sched)
        h = take_step(t, t_stop, state, m, sched, s, w)
        t_new = t_stop if t + h >= t_stop else t + h
        if m.num.scheme == COUPLED and t + h == t_new:
            # first same as last: the fourth stage was evaluated at this state and time
            # (a_4j = b_j), its rates are the next step's first
            copy_into(s.kc[3], dc)
            copy_into(s.kx[3], s.kx[0])
            copy_into(s.kv[3], s.kv[0])
            s.k0_ok[0] = True
        else:
            evaluate(t_new, state, m, sched, s, w, dc)
            s.k0_ok[0] = False
        located_values(state, m, s, w, g1)
        s.stats[1] += 1
        j, _f = earliest_change(g0, g1)
        if j >= 0:
            # a switch inside: to the first crossing (step_located stops there on this
            # step), from the step's start (tried passed as a variable: see loop.run_steps)
            s.k0_ok[0] = False          # the search steps from the start again
            t_new = step_located(t, t_new, state, m, sched, s, w, io, j >= 0)
        else:
            copy_into(g1, g0)
        t = t_new
        clock[K_T] = t
        if t >= t_target:
            t = t_target
            clock[K_T] = t_target
            count[C_STEPS] = target
            s.mid[0] = False
        known = not apply_changes(t, count, sched, P, w)
        if not known:
            evaluate_once(t, state, m, sched, s, w, dc)
        if located_start(t, state, m, sched, s, w, io, known) or not known:
            s.k0_ok[0] = False
        if io.check_fall:
            code = fall_code(q, qd, c)
            if code != RUNNING:
                if io.record_fall and code != DIVERGED and count[C_RECORDS] < rec.shape[0]:
                    append_record(io, t, state, dc, s, w, neural)
                return code
        if count[C_EVENTS] + 4 + MAX_LOCATED > events.shape[0]:
            return EVENTS_FULL
