"""Eq. 11 and eq. 12 inside ``mj_step``: the paper's ground and passive joints as MuJoCo
callbacks, so that ``mj_step``, ``mujoco.rollout`` and the viewer carry them without
taga-mj's step loop.

The model declares them (``models/scene_paper.xml``, :func:`add_declaration`): a custom
``<numeric name="taga_paper_forces">`` holding the packed parameters of eq. 11 and eq. 12
and the geometry that maps MuJoCo's coordinates to the paper's (:data:`DECL`), eight
forceless actuators whose activations hold eq. 11's latches as MuJoCo state
(:data:`LATCH_ACTUATORS`), ``<size nuserdata>`` for the callbacks' work arrays
(:data:`USER`), a ``<user>`` sensor ``eq11_latch`` that asks for the position stage, and
MuJoCo's own contact and limits disabled and its joint damping zero. :func:`install` sets two of
libmujoco's global callbacks to functions compiled from the very kernels the closed
loop calls (:func:`taga_mj.model.body.ground.ground_forces`,
:func:`~taga_mj.model.body.ground.update_latches`,
:func:`taga_mj.model.body.passive.passive_torques`):

* ``mjcb_sensor`` at the position stage: the latches of eq. 11 (a free point below the
  ground latches its rest point, a latched point above it is released). ``mj_step``
  computes the position-stage sensors once per step, at its start, and not at the inner
  stages of RK4 (``mj_forwardSkip(..., skipsensor=1)``), so the latches are held over the
  step, as the loop's held switching holds them.
* ``mjcb_passive``: eq. 11's forces on the heel and toe sites, applied as ``J_site^T F``,
  and eq. 12's torques as the generalized forces ``(A^T C) T_p`` of eq. 15, added to
  ``qfrc_passive`` at every force evaluation (each RK4 stage).

Under MuJoCo's RK4 this is the coupled scheme with held switching, less the controller:
``tests/test_in_step.py`` checks ``mj_step`` with these callbacks against the loop's
coupled held scheme with zero joint torques (to 1e-10 over 0.5 s of a fall onto the
ground), eq. 11 and eq. 12 at one instant against the loop's kernels, and
``mujoco.rollout`` against ``mj_step`` (bit for bit, from a state with latched points).

The callbacks are compiled C functions (numba ``cfunc``); they reach MuJoCo's structs by
the places of their fields, found once per process by writing probe values through the
bindings and searching the structs for them (:func:`_struct_offsets`, checked both
ways), as :func:`taga_mj.sim.engines.mujoco.timestep_view` finds ``opt.timestep``. They
are global to the process: a model without the declaration (checked at every call: the
numeric's tag, ``nuserdata``) gets no force from them, so taga-mj's own engines are
untouched.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass

import mujoco
import numba
import numpy as np
from numba import carray, cfunc, njit, types
from numba.extending import intrinsic

from ...config.packing import SPANS, pack_group
from ...config.params import Config
from ...errors import ConfigError
from ...mjlib import LIB
from . import segments as B
from ...layout import Layout
from .coords import IANG, ROOT_X as B_ROOT, NQ, angle_matrix, reference_angles
from .ground import N_CONTACT, ground_forces, update_latches
from .passive import passive_torques

#: The custom numeric that declares the paper's forces, and its first value (a tag the
#: callbacks check, so that a model without the declaration gets no force).
NUMERIC = "taga_paper_forces"
TAG = 19950611.0
#: The user sensor whose position stage updates eq. 11's latches.
LATCH_SENSOR = "eq11_latch"


_N_G = SPANS["ground"][1] - SPANS["ground"][0]
_N_P = SPANS["passive"][1] - SPANS["passive"][0]
_N_E = SPANS["extensions"][1] - SPANS["extensions"][0]
N_ANGLE = B.N_SEG

#: The numeric's layout: tag, the activation address and actuator id of the latches
#: (:data:`LATCH_ACTUATORS`),
#: the heel and toe site ids (body.CONTACTS order), the qpos
#: address of each angle coordinate (coords.ANGLE_JOINTS order), theta0 (8), the angle
#: matrix A (8 x 8, theta = theta0 + A qpos[IANG]), A^T C (8 x 7, eq. 15's generalized
#: forces of the joint torques), the packed ground (eq. 11), passive (eq. 12) and
#: extensions (the heel pad) groups.
DECL = Layout([("tag", ()), ("act", ()), ("actuator", ()), ("sites", (N_CONTACT,)),
               ("iang", (N_ANGLE,)), ("theta0", (N_ANGLE,)), ("A", (N_ANGLE * N_ANGLE,)),
               ("ATC", (N_ANGLE * B.N_JOINT,)), ("ground", (_N_G,)), ("passive", (_N_P,)),
               ("extensions", (_N_E,))])
#: The userdata's layout: the callbacks' work arrays (``jacp``: each site's translational
#: Jacobian, 3 x nv, computed once per force evaluation for its velocity and its force).
USER = Layout([("pos", (2 * N_CONTACT,)), ("vel", (2 * N_CONTACT,)), ("F", (2 * N_CONTACT,)),
               ("theta", (N_ANGLE,)), ("dtheta", (N_ANGLE,)), ("T", (B.N_JOINT,)),
               ("jacp", (N_CONTACT * 3 * NQ,))])


#: Eq. 11's latches as MuJoCo state: one activation per point and kind (engaged 0/1,
#: then the rest x of each point, body.CONTACTS order), of actuators that exert no
#: force (gain, bias and gear 0) and whose activation, an integrator of ctrl, stays what
#: the latch callback writes over a step (the callback sets their ctrl to 0). Being
#: activations, they are part of MuJoCo's physics state (mjSTATE_ACT): mj_getState /
#: mj_setState, keyframes and mujoco.rollout's initial states carry them.
LATCH_ACTUATORS: tuple[str, ...] = (tuple(f"eq11_engaged_{p}" for p in B.CONTACTS)
                                    + tuple(f"eq11_rest_{p}" for p in B.CONTACTS))


def declaration(cfg: Config, site_ids: np.ndarray, act: int, actuator: int) -> np.ndarray:
    """The numeric's data for ``cfg`` (:data:`DECL`), the sites' ids, the latches'
    first activation address and first actuator id given."""
    out = np.zeros(DECL.width)
    A = angle_matrix()
    for name, value in (("tag", TAG), ("act", act), ("actuator", actuator),
                        ("sites", site_ids), ("iang", IANG),
                        ("theta0", reference_angles(cfg.body)), ("A", A.ravel()),
                        ("ATC", (A.T @ B.JOINT_TORQUE_MAP).ravel()),
                        ("ground", pack_group(cfg.ground)), ("passive", pack_group(cfg.passive)),
                        ("extensions", pack_group(cfg.extensions))):
        DECL.view(out, name)[...] = value
    # 15 significant digits, as every number of the MJCF (mjcf.XML_DIGITS): the file does
    # not change with the last bits of the arithmetic behind theta0
    return np.array([float(f"{x:.15g}") for x in out])


_DS = mujoco.mjtDisableBit
#: What the paper's forces replace, disabled: MuJoCo's contact and joint limits. Its joint
#: damping and springs are zero in the declaring model instead of disabled: MuJoCo calls
#: ``mjcb_passive`` only while one of the two is enabled.
REPLACED = _DS.mjDSBL_CONTACT | _DS.mjDSBL_LIMIT


def add_declaration(spec: mujoco.MjSpec, cfg: Config) -> None:
    """Declare eq. 11 and eq. 12 in ``spec`` (a scene from
    :func:`taga_mj.model.body.mjcf.build_specs`): the numeric, the userdata, the latch
    sensor, MuJoCo's own contact and joint mechanisms disabled (:data:`REPLACED`)."""
    for name in LATCH_ACTUATORS:
        spec.add_actuator(name=name, trntype=mujoco.mjtTrn.mjTRN_JOINT, target=B_ROOT,
                          dyntype=mujoco.mjtDyn.mjDYN_INTEGRATOR,
                          gaintype=mujoco.mjtGain.mjGAIN_FIXED, gainprm=np.zeros(10),
                          biastype=mujoco.mjtBias.mjBIAS_NONE, gear=np.zeros(6),
                          ctrllimited=mujoco.mjtLimited.mjLIMITED_FALSE,
                          actlimited=mujoco.mjtLimited.mjLIMITED_FALSE)
    probe = spec.compile()
    ids = np.array([probe.site(s).id for s in B.CONTACTS], dtype=float)
    first = probe.actuator(LATCH_ACTUATORS[0])
    spec.add_numeric(name=NUMERIC, data=declaration(cfg, ids, int(first.actadr[0]),
                                                    int(first.id)).tolist())
    spec.nuserdata = USER.width
    spec.add_sensor(name=LATCH_SENSOR, type=mujoco.mjtSensor.mjSENS_USER, dim=1,
                    needstage=mujoco.mjtStage.mjSTAGE_POS,
                    datatype=mujoco.mjtDataType.mjDATATYPE_REAL)
    spec.option.disableflags |= int(REPLACED)
    for j in spec.joints:
        j.damping = np.zeros_like(j.damping)
        j.stiffness = np.zeros_like(j.stiffness)
        j.frictionloss = 0.0


def check_model(m: mujoco.MjModel) -> None:
    """Raise ``ConfigError`` unless ``m`` declares the paper's forces as
    :func:`add_declaration` writes them (and as these callbacks read them)."""
    def fail(what: str) -> None:
        raise ConfigError(f"the model does not declare eq. 11 and eq. 12 for mj_step: {what} "
                          "(build it with taga_mj.model.body.mjcf, e.g. models/scene_paper.xml)")
    if m.nnumeric < 1 or m.numeric_adr[0] != 0 or m.numeric(0).name != NUMERIC:
        fail(f"its first custom numeric is not '{NUMERIC}'")
    if m.numeric_size[0] != DECL.width or m.numeric_data[0] != TAG:
        fail(f"'{NUMERIC}' has {m.numeric_size[0]} values, not the {DECL.width} of this "
             "taga-mj")
    if m.nuserdata < USER.width:
        fail(f"nuserdata = {m.nuserdata} < {USER.width}")
    if m.nv != NQ:
        fail(f"nv = {m.nv}, not the body's {NQ}")
    ids = DECL.view(m.numeric_data, "sites")
    for k, name in enumerate(B.CONTACTS):
        if int(ids[k]) != m.site(name).id:
            fail(f"site {name} is id {m.site(name).id}, declared {int(ids[k])}")
    act = int(m.numeric_data[DECL.start["act"]])
    for k, name in enumerate(LATCH_ACTUATORS):
        try:
            a = m.actuator(name)
        except KeyError:
            fail(f"no latch actuator '{name}'")
        if (a.actadr[0] != act + k or a.id != int(m.numeric_data[DECL.start["actuator"]]) + k
                or a.gainprm[0] != 0.0 or np.any(a.gear != 0.0)):
            fail(f"'{name}' is not the forceless latch activation {act + k}")
    try:
        sensor = m.sensor(LATCH_SENSOR)
    except KeyError:
        fail(f"no user sensor '{LATCH_SENSOR}'")
    if (sensor.type[0] != mujoco.mjtSensor.mjSENS_USER
            or sensor.needstage[0] != mujoco.mjtStage.mjSTAGE_POS):
        fail(f"'{LATCH_SENSOR}' is not a user sensor of the position stage")
    if m.opt.disableflags & int(REPLACED) != int(REPLACED):
        fail("MuJoCo's own contact or joint limits are on")
    if np.any(m.dof_damping != 0.0) or np.any(m.jnt_stiffness != 0.0) or np.any(
            m.dof_frictionloss != 0.0):
        fail("a joint has MuJoCo damping, stiffness or friction loss")
    if m.opt.disableflags & int(_DS.mjDSBL_DAMPER) and m.opt.disableflags & int(
            _DS.mjDSBL_SPRING):
        fail("MuJoCo's dampers and springs are both disabled, so mjcb_passive is never called")


# -- the structs' fields ------------------------------------------------------------------

@dataclass(frozen=True)
class Offsets:
    """Byte offsets of the fields the callbacks read in mjModel and mjData."""
    nnumeric: int
    nuserdata: int
    numeric_data: int
    act: int
    ctrl: int
    qpos: int
    qvel: int
    qfrc_passive: int
    userdata: int
    site_xpos: int


def _first(address: int, value: int, what: str, limit: int = 1 << 22) -> int:
    """The first 8-byte-aligned offset from ``address`` at which the int64 ``value``
    lies. The scan reads forward in pages and stops where it finds the value, so it
    reads only the struct up to the field (a field of the struct is found before its
    end)."""
    page = 4096
    for start in range(0, limit, page):
        raw = ctypes.string_at(address + start, page)
        words = np.frombuffer(raw, dtype=np.int64)
        hit = np.flatnonzero(words == value)
        if hit.size:
            return start + 8 * int(hit[0])
    raise RuntimeError(f"{what} not found in its struct")


def _struct_offsets() -> Offsets:
    """The fields' places, found on two probe models whose sizes differ (the first
    offset where ``nnumeric``, ``nuserdata`` hold the one probe's value and the other
    probe's too) and, for the pointers, by their addresses; then each read back through
    the struct of the other probe and compared with the bindings'."""
    xml = ("<mujoco><size nuserdata='{u}'/><custom><numeric name='a' data='1'/>{more}</custom>"
           "<worldbody><body><joint name='j' type='slide'/><geom size='.1'/><site name='s'/>"
           "</body></worldbody><actuator><general joint='j' dyntype='integrator'/></actuator>"
           "</mujoco>")
    probes = [mujoco.MjModel.from_xml_string(xml.format(u=u, more=more)) for u, more in
              ((7919, "".join(f"<numeric name='b{k}' data='2 3'/>" for k in range(6))),
               (104729, ""))]
    datas = [mujoco.MjData(m) for m in probes]
    word = lambda addr, o: ctypes.c_int64.from_address(addr + o).value   # noqa: E731

    def sized(attr: str) -> int:
        a, b = probes
        o = 0
        while True:
            o = _first(a._address + o, int(getattr(a, attr)), f"mjModel.{attr}") + o
            if word(b._address, o) == int(getattr(b, attr)):
                return o
            o += 8

    m, d = probes[0], datas[0]
    def ptr(owner, arr: np.ndarray, what: str) -> int:
        return _first(owner._address, int(arr.ctypes.data), what)
    off = Offsets(nnumeric=sized("nnumeric"), nuserdata=sized("nuserdata"),
                  numeric_data=ptr(m, m.numeric_data, "mjModel.numeric_data"),
                  act=ptr(d, d.act, "mjData.act"), ctrl=ptr(d, d.ctrl, "mjData.ctrl"), qpos=ptr(d, d.qpos, "mjData.qpos"), qvel=ptr(d, d.qvel, "mjData.qvel"),
                  qfrc_passive=ptr(d, d.qfrc_passive, "mjData.qfrc_passive"),
                  userdata=ptr(d, d.userdata, "mjData.userdata"),
                  site_xpos=ptr(d, d.site_xpos, "mjData.site_xpos"))
    m2, d2 = probes[1], datas[1]
    checks = [(word(m2._address, off.nuserdata), m2.nuserdata),
              (word(m2._address, off.nnumeric), m2.nnumeric),
              (word(m2._address, off.numeric_data), m2.numeric_data.ctypes.data),
              (word(d2._address, off.act), d2.act.ctypes.data),
              (word(d2._address, off.ctrl), d2.ctrl.ctypes.data),
              (word(d2._address, off.qpos), d2.qpos.ctypes.data),
              (word(d2._address, off.qvel), d2.qvel.ctypes.data),
              (word(d2._address, off.qfrc_passive), d2.qfrc_passive.ctypes.data),
              (word(d2._address, off.userdata), d2.userdata.ctypes.data),
              (word(d2._address, off.site_xpos), d2.site_xpos.ctypes.data)]
    if any(a != b for a, b in checks):
        raise RuntimeError("the struct offsets found on one probe model do not read another")
    return off


# -- the callbacks ------------------------------------------------------------------------

def _compile(off: Offsets):
    """The two callbacks, compiled for the struct offsets ``off`` (constants of the code)."""
    @intrinsic
    def f64_at(typingctx, addr):
        """The address ``addr`` (an integer) as a float64 pointer."""
        sig = types.CPointer(types.float64)(addr)

        def codegen(context, builder, signature, args):
            return builder.inttoptr(args[0], context.get_value_type(signature.return_type))
        return sig, codegen

    @intrinsic
    def as_void(typingctx, p):
        """A pointer as ``void*``."""
        sig = types.voidptr(p)

        def codegen(context, builder, signature, args):
            return builder.bitcast(args[0], context.get_value_type(types.voidptr))
        return sig, codegen

    jac_site = types.ExternalFunction(
        "mj_jacSite", types.void(types.voidptr, types.voidptr, types.CPointer(types.float64),
                                 types.CPointer(types.float64), types.int32))
    W = 8                                    # bytes per word of the structs
    NM = 1 + max(off.nnumeric, off.nuserdata, off.numeric_data) // W
    ND = 1 + max(off.act, off.ctrl, off.qpos, off.qvel, off.qfrc_passive, off.userdata, off.site_xpos) // W
    NUM_N, USER_N = off.nnumeric // W, off.nuserdata // W
    NUM_D = off.numeric_data // W
    QPOS, QVEL, QFRC = off.qpos // W, off.qvel // W, off.qfrc_passive // W
    UD, SITE, ACT, CTRL = off.userdata // W, off.site_xpos // W, off.act // W, off.ctrl // W
    D, U = DECL, USER
    D_A = D.start['A']
    D_ACT = D.start['act']
    D_ACTUATOR = D.start['actuator']
    D_ATC = D.start['ATC']
    D_EXTENSIONS = D.start['extensions']
    D_GROUND = D.start['ground']
    D_IANG = D.start['iang']
    D_PASSIVE = D.start['passive']
    D_SITES = D.start['sites']
    D_THETA0 = D.start['theta0']
    U_F = U.start['F']
    U_T = U.start['T']
    U_DTHETA = U.start['dtheta']
    U_JACP = U.start['jacp']
    U_POS = U.start['pos']
    U_THETA = U.start['theta']
    U_VEL = U.start['vel']
    n_decl, n_user, nv, tag = D.width, U.width, NQ, TAG
    nc, na, nj = N_CONTACT, N_ANGLE, B.N_JOINT
    n_g, n_p, n_e = _N_G, _N_P, _N_E
    STAGE_POS = int(mujoco.mjtStage.mjSTAGE_POS)

    @njit(error_model="numpy")
    def arrays(mw, dw):
        """The declaration and userdata of a model that declares them, else empty."""
        if mw[NUM_N] < 1 or mw[USER_N] < n_user:
            return carray(f64_at(dw[UD]), (0,)), carray(f64_at(dw[UD]), (0,))
        decl = carray(f64_at(mw[NUM_D]), (n_decl,))
        if decl[0] != tag:
            return carray(f64_at(dw[UD]), (0,)), carray(f64_at(dw[UD]), (0,))
        return decl, carray(f64_at(dw[UD]), (n_user,))

    @njit(error_model="numpy")
    def latch_state(decl, dw):
        """The latches' activations (engaged 0/1 (4), then rest x (4))."""
        return carray(f64_at(dw[ACT] + W * int(decl[D_ACT])), (2 * nc,))

    @njit(error_model="numpy")
    def sites_now(decl, dw, user, with_velocity, m, d):
        """Heel and toe positions (x, z) into user's pos; with ``with_velocity`` their
        Jacobians into jacp and their velocities J qvel into vel."""
        qvel = carray(f64_at(dw[QVEL]), (nv,))
        pos = user[U_POS:U_POS + 2 * nc]
        vel = user[U_VEL:U_VEL + 2 * nc]
        for k in range(nc):
            s = int(decl[D_SITES + k])
            xpos = carray(f64_at(dw[SITE]), (3 * (s + 1),))
            pos[2 * k] = xpos[3 * s]
            pos[2 * k + 1] = xpos[3 * s + 2]
            if with_velocity:                # J_site (3 x nv) of point k, kept for its force
                jac_site(m, d, f64_at(dw[UD] + W * (U_JACP + 3 * nv * k)), f64_at(0), s)
                jp = user[U_JACP + 3 * nv * k:U_JACP + 3 * nv * (k + 1)]
                vx = 0.0
                vz = 0.0
                for i in range(nv):
                    vx += jp[i] * qvel[i]
                    vz += jp[2 * nv + i] * qvel[i]
                vel[2 * k] = vx
                vel[2 * k + 1] = vz

    @cfunc(types.void(types.CPointer(types.int64), types.CPointer(types.int64), types.int32),
           nopython=True, error_model="numpy")
    def latch_callback(m, d, stage):
        if stage != STAGE_POS:               # another user sensor's stage
            return
        mw, dw = carray(m, (NM,)), carray(d, (ND,))
        decl, user = arrays(mw, dw)
        if user.shape[0] == 0:
            return
        sites_now(decl, dw, user, False, as_void(m), as_void(d))
        pos = user[U_POS:U_POS + 2 * nc].reshape((nc, 2))
        latch = latch_state(decl, dw)
        ctrl = carray(f64_at(dw[CTRL] + W * int(decl[D_ACTUATOR])), (2 * nc,))
        ctrl[:] = 0.0                   # the latches' activations stay over the step
        update_latches(pos, latch[:nc], latch[nc:],
                       decl[D_GROUND:D_GROUND + n_g])

    @cfunc(types.void(types.CPointer(types.int64), types.CPointer(types.int64)),
           nopython=True, error_model="numpy")
    def passive_callback(m, d):
        mw, dw = carray(m, (NM,)), carray(d, (ND,))
        decl, user = arrays(mw, dw)
        if user.shape[0] == 0:
            return
        qpos = carray(f64_at(dw[QPOS]), (nv,))
        qvel = carray(f64_at(dw[QVEL]), (nv,))
        qfrc = carray(f64_at(dw[QFRC]), (nv,))
        # eq. 11 on the heel and toe sites, J_site^T F
        sites_now(decl, dw, user, True, as_void(m), as_void(d))
        F = user[U_F:U_F + 2 * nc]
        latch = latch_state(decl, dw)
        ground_forces(user[U_POS:U_POS + 2 * nc].reshape((nc, 2)),
                      user[U_VEL:U_VEL + 2 * nc].reshape((nc, 2)),
                      latch[:nc], latch[nc:],
                      decl[D_GROUND:D_GROUND + n_g], decl[D_EXTENSIONS:D_EXTENSIONS + n_e],
                      F.reshape((nc, 2)))
        for k in range(nc):
            if F[2 * k] == 0.0 and F[2 * k + 1] == 0.0:
                continue
            jp = user[U_JACP + 3 * nv * k:U_JACP + 3 * nv * (k + 1)]
            for i in range(nv):
                qfrc[i] += jp[i] * F[2 * k] + jp[2 * nv + i] * F[2 * k + 1]
        # eq. 12 at the inertial angles theta = theta0 + A qpos[IANG], as (A^T C) T_p
        th = user[U_THETA:U_THETA + na]
        dth = user[U_DTHETA:U_DTHETA + na]
        for i in range(na):
            a = decl[D_THETA0 + i]
            b = 0.0
            for j in range(na):
                c = decl[D_A + na * i + j]
                a += c * qpos[int(decl[D_IANG + j])]
                b += c * qvel[int(decl[D_IANG + j])]
            th[i] = a
            dth[i] = b
        T = user[U_T:U_T + nj]
        passive_torques(th, dth, decl[D_PASSIVE:D_PASSIVE + n_p], T)
        for i in range(na):
            g = 0.0
            for j in range(nj):
                g += decl[D_ATC + nj * i + j] * T[j]
            qfrc[int(decl[D_IANG + i])] += g

    return latch_callback, passive_callback


_STATE: dict = {"compiled": None, "previous": None}


def _cells() -> tuple[ctypes.c_void_p, ctypes.c_void_p]:
    lib = ctypes.CDLL(LIB)
    return ctypes.c_void_p.in_dll(lib, "mjcb_sensor"), ctypes.c_void_p.in_dll(lib, "mjcb_passive")


def install(m: mujoco.MjModel | None = None) -> None:
    """Set libmujoco's ``mjcb_sensor`` and ``mjcb_passive`` to eq. 11's latches and eq. 11
    and eq. 12's forces, for every model of the process that declares them (checked here
    for ``m`` when given: :func:`check_model`). Compiles the callbacks on the first call
    of a process (seconds). Raises ``RuntimeError`` if another callback is set, or under
    ``NUMBA_DISABLE_JIT`` (MuJoCo calls only compiled functions)."""
    if m is not None:
        check_model(m)
    if numba.config.DISABLE_JIT:
        raise RuntimeError("eq. 11 and eq. 12 inside mj_step are compiled callbacks; they are "
                           "not available with NUMBA_DISABLE_JIT=1")
    if _STATE["compiled"] is None:
        _STATE["compiled"] = _compile(_struct_offsets())
    latch, passive = _STATE["compiled"]
    sensor_cell, passive_cell = _cells()
    if _STATE["previous"] is not None:
        return                                                   # installed already
    if sensor_cell.value or passive_cell.value:
        raise RuntimeError("mjcb_sensor or mjcb_passive is set already (another library's "
                           "callback): taga-mj's would replace it; clear it first")
    _STATE["previous"] = (sensor_cell.value, passive_cell.value)
    sensor_cell.value, passive_cell.value = latch.address, passive.address


def uninstall() -> None:
    """Put back the callbacks :func:`install` replaced (none, unless another was set)."""
    if _STATE["previous"] is None:
        return
    sensor_cell, passive_cell = _cells()
    sensor_cell.value, passive_cell.value = _STATE["previous"]
    _STATE["previous"] = None


def installed() -> bool:
    """Whether the callbacks are set."""
    return _STATE["previous"] is not None


def latches(m: mujoco.MjModel, d: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
    """(engaged (4,) bool, x_rest (4,)) of eq. 11 as the callbacks hold them in ``d``
    (the activations of :data:`LATCH_ACTUATORS`)."""
    check_model(m)
    a = int(m.numeric_data[DECL.start["act"]])
    return d.act[a:a + N_CONTACT] != 0.0, d.act[a + N_CONTACT:a + 2 * N_CONTACT].copy()
