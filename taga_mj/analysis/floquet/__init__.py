"""Limit-cycle stability: the walk's periodic orbit, its Floquet multipliers, and the
decay of a small perturbation (``taga-mj experiment floquet``; :func:`main`).

The section. The Poincare section is the **right heel strike**: the right heel's height
above the ground, h = y_heel_r - y_g(x_heel_r), crossing zero downward, the heel landing
alone: the heel-first right strike of :func:`taga_mj.analysis.gait.foot_events` on the loop's
latch events (the whole right foot free, heel and toe unlatched, before the step; the
right heel latched by the loop at its end with the right toe still free: a step that
latches heel and toe together is no strike), located within that integration step.

The coordinates z on it (:class:`Section`), 19 + 28 + n_latched of them:

* ``qpos[1:]`` (9,): MuJoCo's minimal coordinates of the body (:mod:`taga_mj.model.body.coords`:
  rootz, rooty and the 7 joint hinges) without the forward position rootx = the pelvis
  x; ``qvel`` (10,): all of MuJoCo's velocities, the forward speed included. The 24
  inertial coordinates of :class:`~taga_mj.sim.state.SimState` are a function of these
  (eq. 13), so nothing of the body is lost (for the reference engine, which integrates
  the 24 directly, its constraint drift of eq. 13 is dropped).
* ``c`` (28,): the controller's whole state, u_1..u_14 then v_1..v_14. The sensory
  state is not a state: the loop evaluates it from the body and the latches at each step.
* for each heel or toe latched on the section, its rest point x_ft - x_pelvis (eq. 11),
  relative to the body. The latch pattern is part of the section and must be the same
  at every crossing (:meth:`Section.to_z` refuses another one); for the default gait it
  is {toe_l}: the left toe, the left heel having lifted off before the strike.

Dropped, and why: the pelvis x (on flat ground the closed loop is invariant under a
translation of the body with its rest points; keeping it would add a multiplier 1 that
says nothing about stability), the time (no perturbation schedule: the loop is
autonomous), the step count, and the rest points of free points (no force depends on
them; :meth:`Section.from_z` puts them at the point's own x).

**The right heel is free on the section** (the state just before its latch), not
latched at its crossing x. The contact signals s_ron, s_lon of eq. 24 are the ramp 1(x)
of the foot's vertical force, full strength at 0.01 N; a heel latched at the crossing
with the O(dt^2), or for a perturbed z O(1e-6) m, penetration that the interpolation
leaves produces a force of that order (b_g |ydot| pen / 0.01 = 0.01 N at pen = 6e-8 m),
and P then switches steeply on a sliver of z: finite differences fail. Free, the heel
carries no force over the first step whatever its height; the loop latches it at the
end of that step, at its x there, as it latches every point. So z has no rest point of
the right heel.

The return map (:class:`ReturnMap`). P(z): the state made from z (pelvis at x = 0,
t = 0) is stepped through the one loop (:class:`taga_mj.sim.simulate.Runner`, the engine of
:func:`taga_mj.sim.engines.factory.make_engine`) to the next right heel strike. The loop
latches the heel at the end of the step in which it went below the ground; the crossing
is placed inside that step: (qpos, qvel, c) interpolated linearly between the step's
ends, at the fraction a of the step at which the heel's height in that state is zero
(Brent's method; it starts from the linear interpolation h_0 / (h_0 - h_1) of the two
heights, which alone would leave h = O(dt^2)), with the latches of the step's start.
The crossing time t_0 + a dt is off the step grid; P restarts its grid there.

**Located switches.** The loop evaluates the ground force and the controller at the
step's start and holds them over the step (MuJoCo native scheme), and the contact
signals switch within 0.01 N (eq. 24): a contact signal, hence the global states that
gate the rhythmic torques (eq. 25, 29), switches at a step boundary. When a perturbation
moves a touchdown or a foot's lift-off across a boundary, a whole step of torques
switches with it: P jumps, by up to ~5e-3 of a coordinate's range along the orbit for
the default gait, on a sliver of z ~1e-7 wide; the step-end latch of x_ft adds jumps of
v_x dt (the heel strikes sliding back at ~2.7 m/s). With the loop as it is (``located=
False``), P is a sawtooth at that scale: no finite-difference step resolves a Jacobian
(central differences at steps of 1e-8 ... 1e-3 of the ranges disagree by O(1) and
more), Newton does not converge, and the loop's strikes started at the fixed point stay
0.5-2 % (scaled 2-norm; ``raw_loop`` in floquet.json) away from it: the cycle-period
jitter of the 60 s walk (0.06 %). So the return map of this package
(``located=True``, the default) steps the same loop but restarts the step grid at every
such switch inside the stride, located as the strike is:

* every touchdown (a point latched by the loop): the state interpolated to where the
  point's height is zero, the point left free there; the loop latches it at the end of
  the next step (as at the strike);
* every foot's unloading before its lift-off: the state interpolated to where the
  foot's vertical force (heel + toe, eq. 11, as the loop evaluates it: :func:`foot_force`)
  falls through eq. 24's ramp width 0.01 N (:data:`taga_mj.model.functions.RAMP_WIDTH`;
  Brent's method), from which on its contact signal s_ron or s_lon leaves 1.

Between switches the dynamics are the loop's own; the switches are timed to the root
instead of to the step. The orbit is the same to O(dt): the period is 1.12893 s here,
1.1297 s for the 60 s walk; on it P is smooth (central differences at 1e-6 and 1e-7 of
the ranges agree to 1e-6; at 1e-5 to ~0.1 in the worst entry, of the hip_r column, a
kink of an unlocated ramp corner), Newton converges quadratically and iterating P
converges to the fixed point. What remains unlocated: the corners of the
other ramps (the global angle's 0.01 rad, the heels' 1 cm of eq. 24, eq. 11's 1 cm),
which the loop resolves over several steps: kinks, not jumps.

The orbit: Newton's method on F(z) = P(z) - z (:func:`fixed_point`) with DP by central
differences, from the right heel strike after a walk from list K. Coordinates are
scaled by their range along one stride of the orbit (:func:`orbit_scales`); the
finite-difference step is ``fd_step`` (1e-6) times that range: large against the
rounding of P (~1e-13 of the ranges, giving derivative errors ~1e-7) and small against
its curvature and the unlocated kinks (steps of 1e-7 give the same DP to 1e-6).
:func:`run` checks DP at 10 x the step as well.

The multipliers: the eigenvalues of DP at the fixed point, all of them (nothing is
excluded). The section removes the flow direction: every image of P lies on the section
(the heel's height is zero to rounding), so the section's normal n = dh/dz (exact,
through the coordinate Jacobian: :func:`heel_gradient`) is a left null vector of DP and
one multiplier is 0, the time shift's (:func:`normal_gain` measures |n^T DP| / |n|,
~1e-9). DP f, the image of the flow vector, is not 0: a start moved along the orbit
off the section still has its heel latched one step after the start, so P is not
invariant along the flow there; in a basis of the section's tangent plane and f, DP is
block triangular, and its eigenvalues are those of the map on the section and that 0.
For the default gait the smallest |multipliers| are ~1e-10 (that 0 among them, and
neurons whose output f(u) = max(0, u) stays 0 for much of the stride, so that their
states decay as exp(-t / tau)); the largest is a complex pair, |lambda| ~ 0.6, turning
~100 degrees per stride.

Modules (each one purpose; this package holds their public names)::

    floquet/
      section.py     the section and its coordinates z (Section)
      crossing.py    a crossing located inside its step; the located switches (find_crossing)
      returnmap.py   the return maps: ReturnMap (located here), LoopMap (the loop's own)
      newton.py      the orbit's scales, DP by central differences, Newton (fixed_point)
      decay.py       the multipliers, the section's normal, the simulated decay
      stability.py   the whole analysis (run, floquet.json), the loop maps, main
"""

from .crossing import (UNLOAD_STEPS, Crossing, find_crossing, foot_force,
                       interpolate_touchdown, interpolate_unloading)
from .decay import (FIRST_STRIDE, N_STRIDES, PERTURBATION, Decay, half_decay_strides,
                    heel_gradient, multipliers, normal_gain, simulated_decay)
from .newton import FD_STEP, TOL, FixedPoint, fixed_point, jacobian, orbit_scales, scaled_max
from .returnmap import (SCHEME, WALK_S, LoopMap, ReturnMap, loop_strike, loop_to_section,
                        make_runner, walk_to_section)
from .section import (HEEL_R, N_BODY, QPOS_KEPT, TOE_R, Section, SectionError, pattern,
                      point_height)
from .stability import LOOP_MAPS, RAW_STRIDES, RESULT_FILE, loop_multipliers, main, run
