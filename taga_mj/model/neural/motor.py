"""Motor commands (Fig. 5): the rhythmic force controller (eq. 29), the impedance
controller (eq. 30), the muscle torques (eq. 9) and the joint torques (eq. 3, 15).

The 20 muscles of Fig. 4B, in the paper's order (the sides from eq. 15: T_a2, the
right hip, takes muscles 3, 4, 7, 8)::

    1  rectus_abdominis     trunk flexor
    2  erector_spinae       trunk extensor
    3  iliopsoas_r          hip flexor             5  iliopsoas_l
    4  gluteus_maximus_r    hip extensor           6  gluteus_maximus_l
    7  rectus_femoris_r     hip flexor, knee extensor (eps1)     9  rectus_femoris_l
    8  hamstrings_r         hip extensor, knee flexor (eps2)     10 hamstrings_l
    11 biceps_femoris_short_r  knee flexor (short head)          13 biceps_femoris_short_l
    12 vastus_r             knee extensor                        14 vastus_l
    15 tibialis_anterior_r  ankle flexor                         17 tibialis_anterior_l
    16 soleus_r             ankle extensor                       18 soleus_l
    19 gastrocnemius_r      ankle extensor, knee flexor (eps3)   20 gastrocnemius_l

A muscle torque T_mi >= 0 is the muscle's pull; eq. 15 turns the 20 into the 7
joint torques, positive extensor (the convention of :mod:`taga_mj.model.body.segments`).

Every function is a kernel (:mod:`taga_mj.jit`) on the packed parameter spans
``rhythmic`` (p1..p18), ``impedance`` (pi1..pi7) and ``muscle`` (eps1..eps3) of
:func:`taga_mj.config.packing.pack`. Two terms here are **not in Taga (1995)**, each 0
(off) in every shipped configuration but those that name them: the ``posture`` term
(:func:`posture_torques`, for quiet standing) and the impedance extensions ext. 1-3
(:func:`extension_torques`, group ``extensions``, for a human gait), both added to eq.
30's T_mi.

Readings applied (docs/readings.md): right_contact (eq. 29's right-limb terms T_mr3,
T_mr4, T_mr7, T_mr8, T_mr12, T_mr15, T_mr16 read s_ron where s_lon is printed),
second_Ta5 (eq. 15's second T_a5 is T_a6), epsilons (eps1..eps3 are J(a)'s e1..e3).
"""

from __future__ import annotations

import math

import numpy as np

from ..body.segments import (FOOT_L, FOOT_R, JOINTS, PELVIS, SHANK_L, SHANK_R, THIGH_L,
                             THIGH_R)
from ..functions import f1
from ...jit import inline_kernel, kernel
from ...config.packing import EXT_AT, IMP_AT, MUSCLE_AT, POSTURE_AT, RHY_AT as R, pack_group
from ...config.params import MuscleParams
from .sensory import ContactSignals

MUSCLES: tuple[str, ...] = (
    "rectus_abdominis", "erector_spinae",
    "iliopsoas_r", "gluteus_maximus_r", "iliopsoas_l", "gluteus_maximus_l",
    "rectus_femoris_r", "hamstrings_r", "rectus_femoris_l", "hamstrings_l",
    "biceps_femoris_short_r", "vastus_r", "biceps_femoris_short_l", "vastus_l",
    "tibialis_anterior_r", "soleus_r", "tibialis_anterior_l", "soleus_l",
    "gastrocnemius_r", "gastrocnemius_l",
)
N_MUSCLE = len(MUSCLES)

#: Code in P of RhythmicParams.right_contact = "printed" (eq. 29's s_lon as printed).
RIGHT_CONTACT_S_RON, RIGHT_CONTACT_PRINTED = 0, 1
#: Code in P of MuscleParams.second_Ta5 = "printed" (eq. 15 as printed: no T_a6).
SECOND_TA5_T_A6, SECOND_TA5_PRINTED = 0, 1

#: Reference angle of the pelvis in eq. 30 (T_mi3..T_mi6): 0.55 pi.
PELVIS_REFERENCE = 0.55 * math.pi

#: The muscles of the extensions (ext. 1-3, :func:`extension_torques`), by name.
_ILIOPSOAS_R, _ILIOPSOAS_L = MUSCLES.index("iliopsoas_r"), MUSCLES.index("iliopsoas_l")
_GLUTEUS_R, _GLUTEUS_L = MUSCLES.index("gluteus_maximus_r"), MUSCLES.index("gluteus_maximus_l")
_VASTUS_R, _VASTUS_L = MUSCLES.index("vastus_r"), MUSCLES.index("vastus_l")
_BF_SHORT_R, _BF_SHORT_L = (MUSCLES.index("biceps_femoris_short_r"),
                            MUSCLES.index("biceps_femoris_short_l"))
_TIBIALIS_R, _TIBIALIS_L = (MUSCLES.index("tibialis_anterior_r"),
                            MUSCLES.index("tibialis_anterior_l"))
_SOLEUS_R, _SOLEUS_L = MUSCLES.index("soleus_r"), MUSCLES.index("soleus_l")


@kernel
def rhythmic_torques(fu: np.ndarray, c: ContactSignals, s_rst: float, s_lst: float,
                     rp: np.ndarray, T: np.ndarray) -> None:
    """Muscle torques from the rhythm generator, T_mr1..T_mr20 of eq. 29 [N m], into
    ``T`` (20,).

    Args:
      fu: the neurons' outputs f(u_1)..f(u_14).
      c: the contact signals (eq. 24); s_rst, s_lst: eq. 26.
      rp: p1..p18 (list J(d)).
    Notes:
      Eq. 29 with reading right_contact: the right limb's terms use s_ron with s_roff, the
      left limb's s_lon with s_loff. ``rp[R.right_contact]`` (rhythmic.right_contact) = printed
      reads them as printed: "T_mr3 = (s_lon p3 + s_roff p4) f(u3)", and likewise
      T_mr4, T_mr7, T_mr8, T_mr12, T_mr15, T_mr16 (T_mr19 keeps its printed s_ron).
    """
    f1_, f2, f3, f4, f5, f6, f7, f8, f9, f10, f11, f12, f13, f14 = fu
    p1, p2, p3, p4, p5, p6 = rp[R.p1], rp[R.p2], rp[R.p3], rp[R.p4], rp[R.p5], rp[R.p6]
    p7, p8, p9, p10, p11, p12 = rp[R.p7], rp[R.p8], rp[R.p9], rp[R.p10], rp[R.p11], rp[R.p12]
    p13, p14, p15, p16 = rp[R.p13], rp[R.p14], rp[R.p15], rp[R.p16]
    p17, p18 = rp[R.p17], rp[R.p18]
    roff, lon, loff = c.s_roff, c.s_lon, c.s_loff
    # rhythmic.right_contact: s_ron (reading right_contact), or s_lon as printed in the right-limb terms
    ron = lon if rp[R.right_contact] == RIGHT_CONTACT_PRINTED else c.s_ron
    T[0] = p1 * f1_                               # T_mr1
    T[1] = p2 * f2                                # T_mr2
    T[2] = (ron * p3 + roff * p4) * f3            # T_mr3
    T[3] = (ron * p5 + roff * p6) * f4            # T_mr4
    T[4] = (lon * p3 + loff * p4) * f5            # T_mr5
    T[5] = (lon * p5 + loff * p6) * f6            # T_mr6
    T[6] = (ron * p7 + roff * p8) * f3            # T_mr7
    T[7] = (ron * p9 + roff * p10) * f4           # T_mr8
    T[8] = (lon * p7 + loff * p8) * f5            # T_mr9
    T[9] = (lon * p9 + loff * p10) * f6           # T_mr10
    T[10] = s_lst * p11 * f7                      # T_mr11
    T[11] = (ron * p12 + roff * p13) * f8         # T_mr12
    T[12] = s_rst * p11 * f9                      # T_mr13
    T[13] = (lon * p12 + loff * p13) * f10        # T_mr14
    T[14] = (ron * p14 + roff * p15) * f11        # T_mr15
    T[15] = (ron * p16 + roff * p17) * f12        # T_mr16
    T[16] = (lon * p14 + loff * p15) * f13        # T_mr17
    T[17] = (lon * p16 + loff * p17) * f14        # T_mr18
    T[18] = c.s_ron * p18 * f12                   # T_mr19 (s_ron as printed)
    T[19] = lon * p18 * f14                       # T_mr20


@kernel
def impedance_torques(theta: np.ndarray, dtheta: np.ndarray, c: ContactSignals,
                      s_rst: float, s_lst: float, ip: np.ndarray, T: np.ndarray) -> None:
    """Muscle torques from the impedance controller, T_mi1..T_mi20 of eq. 30 [N m],
    into ``T`` (20,).

    Args:
      theta, dtheta: the 8 inertial angles and rates (paper theta_1..theta_8).
      ip: pi1..pi7 (list J(f)).
    Notes:
      Eq. 30 as printed: trunk always; hips (through the pelvis angle) while
      that foot is on the ground; knee extensors and ankle viscosity in that
      limb's half of the cycle (s_rst, s_lst). T_mi7..T_mi11, T_mi13, T_mi19,
      T_mi20 are zero.
    """
    th1, th2, th3, th4, th5, th6 = theta[0], theta[1], theta[2], theta[3], theta[4], theta[5]
    w1, w2, w3, w4, w5, w6, w7, w8 = dtheta
    pi1, pi2, pi3, pi4 = ip[IMP_AT.pi1], ip[IMP_AT.pi2], ip[IMP_AT.pi3], ip[IMP_AT.pi4]
    pi5, pi6, pi7 = ip[IMP_AT.pi5], ip[IMP_AT.pi6], ip[IMP_AT.pi7]
    ron, lon = c.s_ron, c.s_lon
    flex_pelvis = pi3 * f1(PELVIS_REFERENCE - th2) + pi4 * f1(-w2)
    ext_pelvis = pi3 * f1(th2 - PELVIS_REFERENCE) + pi4 * f1(w2)
    T[:] = 0.0                                             # T_mi7..T_mi11, T_mi13, T_mi19, T_mi20
    T[0] = pi1 * f1(th2 - th1) + pi2 * f1(w2 - w1)         # T_mi1
    T[1] = pi1 * f1(th1 - th2) + pi2 * f1(w1 - w2)         # T_mi2
    T[2], T[3] = ron * flex_pelvis, ron * ext_pelvis       # T_mi3, T_mi4
    T[4], T[5] = lon * flex_pelvis, lon * ext_pelvis       # T_mi5, T_mi6
    T[11] = s_rst * pi5 * f1(th5 - th3) + s_rst * pi6 * f1(w5 - w3)   # T_mi12
    T[13] = s_lst * pi5 * f1(th6 - th4) + s_lst * pi6 * f1(w6 - w4)   # T_mi14
    T[14] = s_rst * pi7 * f1(w7 - w5)                      # T_mi15
    T[15] = s_rst * pi7 * f1(w5 - w7)                      # T_mi16
    T[16] = s_lst * pi7 * f1(w8 - w6)                      # T_mi17
    T[17] = s_lst * pi7 * f1(w6 - w8)                      # T_mi18


@kernel
def posture_torques(theta: np.ndarray, dtheta: np.ndarray, c: ContactSignals,
                    pp: np.ndarray, T: np.ndarray) -> None:
    """The posture term, **not in Taga (1995)** (:class:`~taga_mj.config.params.
    PostureParams`), added to the impedance torques ``T`` (20,): stiffness and viscosity
    of each knee and ankle about its set angle while that foot is on the ground (s_ron,
    s_lon of eq. 24), on the muscles of eq. 30's knee and ankle terms. With d the joint
    angle of eq. 12 (knee theta_thigh - theta_shank, ankle theta_shank - theta_foot), w
    its rate and a the set angle, the muscle that raises d takes k f(a - d) + b f(-w) and
    the one that lowers it k f(d - a) + b f(w): at the knees the extensors T_mi12, T_mi14
    and the flexors T_mi11, T_mi13; at the ankles the flexors T_mi15, T_mi17 and the
    extensors T_mi16, T_mi18 (as p_i7 f(dtheta7 - dtheta5) on T_mi15 resists d falling).
    Nothing when every gain is 0, the paper's model."""
    kk, bk, ak = pp[POSTURE_AT.k_knee], pp[POSTURE_AT.b_knee], pp[POSTURE_AT.knee_angle]
    ka, ba, aa = pp[POSTURE_AT.k_ankle], pp[POSTURE_AT.b_ankle], pp[POSTURE_AT.ankle_angle]
    if kk == 0.0 and bk == 0.0 and ka == 0.0 and ba == 0.0:
        return
    for side in range(2):                       # 0 right, 1 left
        on = c.s_ron if side == 0 else c.s_lon
        thigh, shank, foot = _LIMB_SEGMENTS[side]
        _restoring_pair(on, kk, bk, ak, theta[thigh] - theta[shank],        # the knee
                        dtheta[thigh] - dtheta[shank], T, _KNEE_EXTENSOR[side],
                        _KNEE_FLEXOR[side])
        _restoring_pair(on, ka, ba, aa, theta[shank] - theta[foot],          # the ankle
                        dtheta[shank] - dtheta[foot], T, _ANKLE_FLEXOR[side],
                        _ANKLE_EXTENSOR[side])


#: Per limb (right, left): its thigh, shank and foot, and the muscles of the restoring
#: pairs at its hip (the flexor raises d: T_mi3, T_mi5; the extensor T_mi4, T_mi6), knee
#: (the extensor raises d: T_mi12, T_mi14; the flexor T_mi11, T_mi13) and ankle (the
#: flexor raises d: T_mi15, T_mi17; the extensor T_mi16, T_mi18).
_LIMB_SEGMENTS = ((THIGH_R, SHANK_R, FOOT_R), (THIGH_L, SHANK_L, FOOT_L))
_HIP_FLEXOR, _HIP_EXTENSOR = (_ILIOPSOAS_R, _ILIOPSOAS_L), (_GLUTEUS_R, _GLUTEUS_L)
_KNEE_EXTENSOR, _KNEE_FLEXOR = (_VASTUS_R, _VASTUS_L), (_BF_SHORT_R, _BF_SHORT_L)
_ANKLE_FLEXOR, _ANKLE_EXTENSOR = (_TIBIALIS_R, _TIBIALIS_L), (_SOLEUS_R, _SOLEUS_L)


@inline_kernel
def _restoring_pair(gate: float, k: float, b: float, a: float, d: float, w: float,
                    T: np.ndarray, raise_d: int, lower_d: int) -> None:
    """Add a stiffness k and viscosity b of a joint angle d (rate w) about its set angle
    a, gated by ``gate``, to the antagonist pair of muscles ``raise_d`` (the one whose pull
    raises d) and ``lower_d``: T[raise_d] += gate (k f(a - d) + b f(-w)), T[lower_d] +=
    gate (k f(d - a) + b f(w)). The pair's net pull is gate (k (a - d) - b w), linear in
    d and w (no kink but the gate's)."""
    T[raise_d] += gate * (k * f1(a - d) + b * f1(-w))
    T[lower_d] += gate * (k * f1(d - a) + b * f1(w))


@inline_kernel
def _extension_limb(swing: float, stance: float, ep: np.ndarray, theta: np.ndarray,
                    dtheta: np.ndarray, side: int, T: np.ndarray) -> None:
    """Ext. 1-3 of :func:`extension_torques` for one limb (``side`` 0 right, 1 left: its
    segments and muscles), with its swing gate (s_roff or s_loff) and stance gate (s_rst
    or s_lst)."""
    thigh, shank, foot = _LIMB_SEGMENTS[side]
    ka, ba = ep[EXT_AT.k_swing_ankle], ep[EXT_AT.b_swing_ankle]
    kh, bh = ep[EXT_AT.k_swing_hip], ep[EXT_AT.b_swing_hip]
    kk, bk = ep[EXT_AT.k_stance_knee], ep[EXT_AT.b_stance_knee]
    if ka != 0.0 or ba != 0.0:                  # ext. 1, the swing ankle
        _restoring_pair(swing, ka, ba, ep[EXT_AT.swing_ankle_angle],
                        theta[shank] - theta[foot], dtheta[shank] - dtheta[foot], T,
                        _ANKLE_FLEXOR[side], _ANKLE_EXTENSOR[side])
    if kh != 0.0 or bh != 0.0:                  # ext. 2, the swing hip
        _restoring_pair(swing, kh, bh, ep[EXT_AT.swing_hip_angle],
                        theta[PELVIS] - theta[thigh], dtheta[PELVIS] - dtheta[thigh], T,
                        _HIP_FLEXOR[side], _HIP_EXTENSOR[side])
    if kk != 0.0 or bk != 0.0:                  # ext. 3, the stance knee
        _restoring_pair(stance, kk, bk, ep[EXT_AT.stance_knee_angle],
                        theta[thigh] - theta[shank], dtheta[thigh] - dtheta[shank], T,
                        _KNEE_EXTENSOR[side], _KNEE_FLEXOR[side])


@kernel
def extension_torques(theta: np.ndarray, dtheta: np.ndarray, c: ContactSignals,
                      s_rst: float, s_lst: float, ep: np.ndarray, T: np.ndarray) -> None:
    """The impedance extensions, **not in Taga (1995)** (:class:`~taga_mj.config.params.
    ExtensionParams`, ext. 1-3), added to the impedance torques ``T`` (20,) on the muscles
    of eq. 30, as :func:`posture_torques` adds its term.

    With d the joint angle of eq. 12 (hip theta_pelvis - theta_thigh, knee theta_thigh -
    theta_shank, ankle theta_shank - theta_foot), w its rate, a the set angle and k, b
    the term's gains, the muscle whose pull raises d takes g (k f(a - d) + b f(-w)) and
    its antagonist g (k f(d - a) + b f(w)) (:func:`_restoring_pair`), g the gate. For the
    right limb (the left: s_loff, s_lst and the muscles 5, 6, 13, 14, 17, 18)::

        ext. 1  swing ankle   g = s_roff   T_mi15 (raises d), T_mi16   k_swing_ankle, ...
        ext. 2  swing hip     g = s_roff   T_mi3  (raises d), T_mi4    k_swing_hip, ...
        ext. 3  stance knee   g = s_rst    T_mi12 (raises d), T_mi11   k_stance_knee, ...

    so that eq. 15's joint torques (extensor positive) gain, on the right limb,

        ext. 1  T_a6 += s_roff (k (d - a) + b w)      (an extensor lowers the ankle's d)
        ext. 2  T_a2 += s_roff (k (d - a) + b w)      (an extensor lowers the hip's d)
        ext. 3  T_a4 += s_rst (k (a - d) - b w)       (an extensor raises the knee's d)

    each a restoring spring and damper about a. The gates are the paper's own: s_roff =
    1 - s_ron of eq. 24 (the foot off the ground, eq. 29's swing gate) for the swing
    terms; s_rst of eq. 26 (eq. 30's knee gate: from that foot's contact ahead of the
    other through single stance, not in the push-off's double stance) for the stance
    knee. The pairs' net torques are linear in d and w, so the located switching
    (:mod:`taga_mj.sim.switching`) has no new kink to find: the gates' ramps are listed
    there already. Nothing when every gain is 0, the paper's model."""
    ka, ba = ep[EXT_AT.k_swing_ankle], ep[EXT_AT.b_swing_ankle]
    kh, bh = ep[EXT_AT.k_swing_hip], ep[EXT_AT.b_swing_hip]
    kk, bk = ep[EXT_AT.k_stance_knee], ep[EXT_AT.b_stance_knee]
    if ka == 0.0 and ba == 0.0 and kh == 0.0 and bh == 0.0 and kk == 0.0 and bk == 0.0:
        return
    _extension_limb(c.s_roff, s_rst, ep, theta, dtheta, 0, T)
    _extension_limb(c.s_loff, s_lst, ep, theta, dtheta, 1, T)


@kernel
def muscle_torques(T_mr: np.ndarray, T_mi: np.ndarray, T_m: np.ndarray) -> None:
    """Eq. 9: T_mi = T_mri + T_mii, the total torque of each of the 20 muscles, into T_m."""
    for i in range(T_m.shape[0]):
        T_m[i] = T_mr[i] + T_mi[i]


@kernel
def fill_joint_matrix(mp: np.ndarray, C: np.ndarray) -> None:
    """C of eq. 3, (7, 20), into ``C``; ``mp`` = (eps1, eps2, eps3, second_Ta5). See
    :func:`joint_matrix`."""
    e1, e2, e3 = mp[MUSCLE_AT.eps1], mp[MUSCLE_AT.eps2], mp[MUSCLE_AT.eps3]
    C[:, :] = 0.0
    # (joint, muscle) in the paper's 1-based numbering, eq. 15 with reading second_Ta5
    C[1 - 1, 2 - 1], C[1 - 1, 1 - 1] = 1.0, -1.0
    C[2 - 1, 4 - 1], C[2 - 1, 3 - 1], C[2 - 1, 8 - 1], C[2 - 1, 7 - 1] = 1.0, -1.0, 1.0, -1.0
    C[3 - 1, 6 - 1], C[3 - 1, 5 - 1], C[3 - 1, 10 - 1], C[3 - 1, 9 - 1] = 1.0, -1.0, 1.0, -1.0
    C[4 - 1, 12 - 1], C[4 - 1, 11 - 1] = 1.0, -1.0
    C[4 - 1, 7 - 1], C[4 - 1, 8 - 1], C[4 - 1, 19 - 1] = e1, -e2, -e3
    C[5 - 1, 14 - 1], C[5 - 1, 13 - 1] = 1.0, -1.0
    C[5 - 1, 9 - 1], C[5 - 1, 10 - 1], C[5 - 1, 20 - 1] = e1, -e2, -e3
    C[6 - 1, 16 - 1], C[6 - 1, 15 - 1], C[6 - 1, 19 - 1] = 1.0, -1.0, 1.0
    if mp[MUSCLE_AT.second_Ta5] == SECOND_TA5_PRINTED:
        # muscle.second_Ta5 = printed: eq. 15 prints "T_a5 = T_m16 - T_m15 + T_m19" a second
        # time and no T_a6; the first T_a5 (the left knee, T_a4's mirror) is kept and the
        # right ankle has no active torque
        C[6 - 1, :] = 0.0
    C[7 - 1, 18 - 1], C[7 - 1, 17 - 1], C[7 - 1, 20 - 1] = 1.0, -1.0, 1.0


def joint_matrix(m: MuscleParams) -> np.ndarray:
    """C of eq. 3, (7, 20): T_a = C T_m, rows :data:`taga_mj.model.body.segments.JOINTS`, columns
    :data:`MUSCLES`.

    Notes:
      Eq. 15 with reading second_Ta5 (paper indices, T_a positive extensor)::

        T_a1 = T_m2 - T_m1
        T_a2 = T_m4 - T_m3 + T_m8 - T_m7
        T_a3 = T_m6 - T_m5 + T_m10 - T_m9
        T_a4 = T_m12 - T_m11 + eps1 T_m7 - eps2 T_m8 - eps3 T_m19
        T_a5 = T_m14 - T_m13 + eps1 T_m9 - eps2 T_m10 - eps3 T_m20
        T_a6 = T_m16 - T_m15 + T_m19
        T_a7 = T_m18 - T_m17 + T_m20
    """
    C = np.empty((len(JOINTS), N_MUSCLE))
    fill_joint_matrix(pack_group(m), C)
    C.setflags(write=False)
    return C


@kernel
def joint_torques(C: np.ndarray, T_m: np.ndarray, T_a: np.ndarray) -> None:
    """Eq. 3 / 15: the active joint torques T_a = C T_m, (7,) [N m], extensor positive,
    into ``T_a``."""
    for i in range(C.shape[0]):
        s = 0.0
        for j in range(C.shape[1]):
            s += C[i, j] * T_m[j]
        T_a[i] = s