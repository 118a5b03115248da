"""The MJCF body and scene: generated from the parameters, named, placed where
taga_mj.model.body.segments says, with joint ranges where eq. 12's limits begin."""

from __future__ import annotations

import dataclasses
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest

from taga_mj.model.body import segments as B
from taga_mj.model.body import coords as C
from taga_mj.model.body import mjcf
from taga_mj.config.load import load_config
from taga_mj.config.params import paper_config
from taga_mj.errors import ConfigError
from taga_mj.model.body.passive import joint_angles, joint_ranges, passive_torques_q

ROOT = Path(__file__).resolve().parent.parent
MODELS = ROOT / "models"
N_RANDOM = 200
POS_TOL = 1e-12          # m / rad: rounding of the kinematic chain


@pytest.fixture(scope="module")
def model(cfg):
    return mjcf.load_model(cfg)


# -- the committed files ------------------------------------------------------------

def test_committed_models_are_generated_from_the_default_config():
    xml = mjcf.build_xml(load_config("default"))
    for name, text in ((mjcf.BODY_FILE, xml.body), (mjcf.SCENE_FILE, xml.scene),
                       (mjcf.PAPER_SCENE_FILE, xml.paper)):
        committed = (MODELS / name).read_text()
        assert committed == text, (f"models/{name} is out of date; run "
                                   "`.venv/bin/python scripts/make_models.py`")


def test_scene_loads_from_disk_as_the_viewer_does():
    # `python -m mujoco.viewer --mjcf models/scene.xml` calls MjModel.from_xml_path.
    m = mujoco.MjModel.from_xml_path(str(MODELS / mjcf.SCENE_FILE))
    assert m.nq == C.NQ and m.nbody == 1 + B.N_SEG
    assert m.vis.global_.offwidth >= 1280 and m.vis.global_.offheight >= 720
    cam = m.camera("side")
    assert cam.mode[0] == mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM


def _numeric_arrays(m: mujoco.MjModel) -> dict[str, np.ndarray]:
    """Every numeric array of a compiled model and of its options, by name."""
    out = {a: getattr(m, a) for a in dir(m) if not a.startswith("_")}
    out.update({f"opt.{a}": np.asarray(getattr(m.opt, a)) for a in dir(m.opt)
                if not a.startswith("_") and isinstance(getattr(m.opt, a), (int, float, np.ndarray))})
    return {k: v for k, v in out.items() if isinstance(v, np.ndarray) and v.dtype.kind in "fiub"}


@pytest.mark.parametrize("name", ["paper", "mujoco"])
def test_saved_scene_compiles_to_the_spec_model(name):
    """scene.xml is the spec saved as written: parsed again, it compiles to the very
    same model (every array to the bit), so the numbers were set as written."""
    cfg = load_config(name)
    from_spec = _numeric_arrays(mjcf.load_model(cfg))
    from_text = _numeric_arrays(mujoco.MjModel.from_xml_string(mjcf.build_xml(cfg).scene))
    assert from_spec.keys() == from_text.keys()
    differ = [k for k in from_spec if not np.array_equal(from_spec[k], from_text[k], equal_nan=True)]
    assert not differ, differ


#: What the body of taga8.xml and the body inside scene.xml must share, per element.
BODY_ATTRIBUTES = {
    mujoco.mjtObj.mjOBJ_BODY: ("pos", "quat", "ipos", "iquat", "mass", "inertia", "parentid",
                               "invweight0"),
    mujoco.mjtObj.mjOBJ_JOINT: ("type", "axis", "pos", "range", "limited", "solref", "solimp",
                                "qposadr", "dofadr", "invweight0"),
    mujoco.mjtObj.mjOBJ_GEOM: ("type", "size", "pos", "quat", "contype", "conaffinity", "rgba"),
    mujoco.mjtObj.mjOBJ_SITE: ("pos", "size", "bodyid"),
    mujoco.mjtObj.mjOBJ_ACTUATOR: ("gear", "trnid", "gainprm", "biasprm", "ctrllimited"),
}


def test_body_file_is_the_body_of_the_scene(cfg, model):
    """taga8.xml alone and scene.xml (which carries the body inline, MjSpec writing
    no <include>) hold one body: element by element the same, and the same keyframe."""
    alone = mujoco.MjModel.from_xml_string(mjcf.build_xml(cfg).body)
    accessor = {mujoco.mjtObj.mjOBJ_BODY: "body", mujoco.mjtObj.mjOBJ_JOINT: "joint",
                mujoco.mjtObj.mjOBJ_GEOM: "geom", mujoco.mjtObj.mjOBJ_SITE: "site",
                mujoco.mjtObj.mjOBJ_ACTUATOR: "actuator"}
    for kind, attributes in BODY_ATTRIBUTES.items():
        n = {"body": alone.nbody, "joint": alone.njnt, "geom": alone.ngeom, "site": alone.nsite,
             "actuator": alone.nu}[accessor[kind]]
        for i in range(1 if kind == mujoco.mjtObj.mjOBJ_BODY else 0, n):
            name = mujoco.mj_id2name(alone, kind, i)
            a, b = getattr(alone, accessor[kind])(name), getattr(model, accessor[kind])(name)
            for attr in attributes:
                assert np.array_equal(getattr(a, attr), getattr(b, attr)), (name, attr)
    assert np.array_equal(alone.dof_damping, model.dof_damping)
    assert np.array_equal(alone.key_qpos, model.key_qpos)
    assert np.array_equal(alone.key_qvel, model.key_qvel)
    for attr in ("timestep", "gravity", "integrator", "cone", "impratio"):
        assert np.array_equal(getattr(alone.opt, attr), getattr(model.opt, attr)), attr


def _significant_digits(token: str) -> int:
    mantissa = token.lstrip("+-").lower().split("e")[0].replace(".", "")
    return len(mantissa.strip("0")) or 1


@pytest.mark.parametrize("filename", [mjcf.BODY_FILE, mjcf.SCENE_FILE, mjcf.PAPER_SCENE_FILE])
def test_committed_numbers_have_at_most_xml_digits(filename):
    """The digits policy: every number in the committed files has at most XML_DIGITS
    significant digits (values are rounded before they are set on the spec)."""
    longest = {}
    for el in ET.parse(MODELS / filename).getroot().iter():
        for attr, value in el.attrib.items():
            for token in value.split():
                try:
                    float(token)
                except ValueError:
                    continue
                longest[(el.tag, attr)] = max(longest.get((el.tag, attr), 0),
                                              _significant_digits(token))
    too_long = {k: n for k, n in longest.items() if n > mjcf.XML_DIGITS}
    assert not too_long, too_long


def test_body_file_has_no_floor_light_or_camera():
    root = ET.parse(MODELS / mjcf.BODY_FILE).getroot()
    assert not root.findall(".//light") and not root.findall(".//camera")
    assert all(g.get("type") != "plane" for g in root.iter("geom"))


def test_every_element_is_named(model):
    kinds = {
        mujoco.mjtObj.mjOBJ_BODY: model.nbody, mujoco.mjtObj.mjOBJ_JOINT: model.njnt,
        mujoco.mjtObj.mjOBJ_GEOM: model.ngeom, mujoco.mjtObj.mjOBJ_SITE: model.nsite,
        mujoco.mjtObj.mjOBJ_CAMERA: model.ncam, mujoco.mjtObj.mjOBJ_LIGHT: model.nlight,
        mujoco.mjtObj.mjOBJ_ACTUATOR: model.nu, mujoco.mjtObj.mjOBJ_SENSOR: model.nsensor,
        mujoco.mjtObj.mjOBJ_MATERIAL: model.nmat, mujoco.mjtObj.mjOBJ_TEXTURE: model.ntex,
        mujoco.mjtObj.mjOBJ_KEY: model.nkey, mujoco.mjtObj.mjOBJ_PAIR: model.npair,
    }
    unnamed = [f"{kind.name}[{i}]" for kind, n in kinds.items() for i in range(n)
               if not (kind == mujoco.mjtObj.mjOBJ_BODY and i == 0)     # the world
               and not mujoco.mj_id2name(model, kind, i)]
    assert not unnamed, f"unnamed elements: {unnamed}"
    assert model.nsite >= len(B.CONTACTS) + B.N_JOINT and model.npair == len(B.CONTACTS)


def test_every_named_element_of_the_paper_is_there(model):
    for s in B.SEGMENTS:
        model.body(s)
    for j in B.JOINTS:
        model.joint(j), model.site(j), model.actuator(j)
    for c in mjcf.CONTACT_SITES:
        model.site(c), model.geom(c), model.pair(c)


# -- inertia and parameters ------------------------------------------------------------

def test_inertials_are_the_paper_values(cfg, model):
    geom = B.Geometry.from_params(cfg.body)
    for i, s in enumerate(B.SEGMENTS):
        b = model.body(s)
        assert b.mass[0] == geom.mass[i], s
        assert b.inertia[1] == geom.inertia[i], s           # I_yy is what planar motion sees
    assert np.all(model.dof_armature == 0.0)
    assert model.opt.timestep == cfg.sim.dt
    assert np.array_equal(model.opt.gravity, [0.0, 0.0, -cfg.body.g])


def _eq12(p, j: int, d: float, w: float) -> float:
    """Eq. 12's torque T_pj at joint angle d_j = d and rate w_j = w."""
    theta, rate = np.zeros(B.N_SEG), np.zeros(B.N_SEG)
    a = B.JOINT_SEGMENTS[j][0]                 # d_j = theta_a - theta_b, theta_b = 0
    theta[a], rate[a] = d, w
    q, qd = np.zeros(B.N_Q), np.zeros(B.N_Q)
    q[B.TH], qd[B.TH] = theta, rate
    return float(passive_torques_q(q, qd, p)[j])


#: MuJoCo's inverse weights scale solref after rounding to INVWEIGHT_DIGITS
#: significant digits: half a unit in the last digit kept, relative.
INVWEIGHT_REL = 0.5 * 10.0 ** (1 - mjcf.INVWEIGHT_DIGITS)


@pytest.mark.parametrize("name", ["paper", "mujoco"])
def test_hinge_damping_and_limits_are_eq12(name):
    """Read off eq. 12 (passive_torques_q), independently of the MJCF builder: the
    hinge's damping is its linear viscosity inside the free range; beyond the upper
    end of d_j's range (the knee: hyperextension) the limit's stiffness k and the
    damping b of b f(excess) w give solreflimit = (-k w, -b W w), w =
    dof_invweight0, W = mujoco_contact.limit_width, solimplimit[2]."""
    cfg = load_config(name)
    m = mjcf.load_model(cfg)
    p, width = cfg.passive, cfg.mujoco_contact.limit_width
    delta, rate = 1e-3, 1.0
    for j, (lo, hi) in enumerate(joint_ranges(p)):
        jnt = m.joint(B.JOINTS[j])
        dof = jnt.dofadr[0]
        viscous = abs(_eq12(p, j, (lo + hi) / 2, rate) - _eq12(p, j, (lo + hi) / 2, 0.0)) / rate
        k = abs(_eq12(p, j, hi + 2 * delta, 0.0) - _eq12(p, j, hi + delta, 0.0)) / delta
        b = abs((_eq12(p, j, hi + delta, rate) - _eq12(p, j, hi + delta, 0.0))
                - (_eq12(p, j, hi - delta, rate) - _eq12(p, j, hi - delta, 0.0))) / (delta * rate)
        w = m.dof_invweight0[dof]
        assert m.dof_damping[dof] == pytest.approx(viscous, rel=1e-12), jnt.name
        assert list(jnt.solref) == pytest.approx([-k * w, -b * width * w], rel=INVWEIGHT_REL), jnt.name
        assert list(jnt.solimp) == pytest.approx([mjcf.LIMIT_DMIN, mjcf.LIMIT_DMAX, width, 0.5, 1.0])


@pytest.mark.parametrize("name", ["paper", "mujoco"])
def test_contact_pairs_are_the_ground_law_over_the_foot_weight(name):
    """solref = (-k_g w, -damping_scale b_g w), w = body_invweight0 of the feet (both
    the same), small impedance ramping over mujoco_contact.ramp_width, Coulomb
    friction and the tangential damping rate of the configuration; each heel and toe
    sphere, of radius mujoco_contact.radius, meets the collision plane that much below
    y_g exactly when its site reaches y_g."""
    cfg = load_config(name)
    m = mjcf.load_model(cfg)
    g, mc = cfg.ground, cfg.mujoco_contact
    w_feet = [m.body_invweight0[m.body(f).id, 0] for f in ("foot_r", "foot_l")]
    assert w_feet[0] == pytest.approx(w_feet[1], rel=1e-12)
    w = w_feet[0]
    ground = m.geom("ground")
    assert ground.type[0] == mujoco.mjtGeom.mjGEOM_PLANE
    for c in mjcf.CONTACT_SITES:
        pair = m.pair(c)
        assert (pair.geom1[0], pair.geom2[0]) == (ground.id, m.geom(c).id)
        assert pair.dim[0] == 3
        assert list(pair.solref) == pytest.approx([-g.k_g * w, -mc.damping_scale * g.b_g * w],
                                                  rel=INVWEIGHT_REL)
        assert list(pair.solimp) == pytest.approx([mjcf.CONTACT_DMIN, mjcf.CONTACT_DMAX,
                                                   mc.ramp_width, 0.5, 1.0])
        assert list(pair.friction[:2]) == [mc.friction, mc.friction]
        assert list(m.pair_solreffriction[pair.id]) == pytest.approx(
            [-1.0, -mc.friction_rate / cfg.sim.dt * mjcf.CONTACT_DMAX])
        sphere = m.geom(c)
        assert sphere.type[0] == mujoco.mjtGeom.mjGEOM_SPHERE
        assert sphere.size[0] == cfg.mujoco_contact.radius
        assert np.array_equal(sphere.pos, m.site(c).pos) and sphere.bodyid[0] == m.site(c).bodyid[0]
    assert ground.pos[2] == pytest.approx(g.height - cfg.mujoco_contact.radius, abs=1e-15)
    assert m.opt.impratio == pytest.approx(1.0 / mjcf.CONTACT_DMAX)


def test_a_fixed_tangential_damping_rate_is_the_same_at_every_step():
    """mujoco_contact.friction_damping (1/s) sets the frictional rows' damping whatever
    sim.dt; 0 keeps friction_rate / dt, which doubles when the step halves."""
    def b(*sets):
        m = mjcf.load_model(load_config("mujoco", list(sets)))
        return m.pair_solreffriction[:, 1] / -mjcf.CONTACT_DMAX
    per_step = [b(f"sim.dt={dt}", "mujoco_contact.friction_damping=0") for dt in
                (0.00025, 0.000125)]
    assert per_step[0] == pytest.approx(2000.0) and per_step[1] == pytest.approx(4000.0)
    # the shipped 'mujoco' configuration: the rate it had at 0.25 ms, at every step
    assert [b(f"sim.dt={dt}")[0] for dt in (0.00025, 0.000125)] == [2000.0, 2000.0]
    fixed = [b(f"sim.dt={dt}", "mujoco_contact.friction_damping=3000") for dt in
             (0.00025, 0.000125)]
    assert fixed[0] == pytest.approx(3000.0) and fixed[1] == pytest.approx(3000.0)
    with pytest.raises(ConfigError, match="friction_damping"):
        load_config("mujoco", ["mujoco_contact.friction_damping=-1"])


def test_override_of_a_body_parameter_reaches_the_model():
    base = paper_config()
    heavy = dataclasses.replace(base, body=dataclasses.replace(base.body, m_H=base.body.m_H + 20.0,
                                                               l_s=0.25, I_s=0.06))
    m0, m1 = mjcf.load_model(base), mjcf.load_model(heavy)
    assert m1.body("hat").mass[0] == base.body.m_H + 20.0
    assert m1.body("shank_r").inertia[1] == 0.06
    assert m1.body("foot_r").pos[2] == pytest.approx(-0.5) and m0.body("foot_r").pos[2] == -0.4
    assert mujoco.mj_getTotalmass(m1) == pytest.approx(mujoco.mj_getTotalmass(m0) + 20.0)


# -- frames: MuJoCo's bodies and sites are where taga_mj.model.body.segments puts them ---------

def test_standing_pose_at_qpos0(cfg, model, coords):
    d = mujoco.MjData(model)
    mujoco.mj_forward(model, d)
    for c in mjcf.CONTACT_SITES:                       # soles flat on y = 0
        assert abs(d.site(c).xpos[2]) < POS_TOL, c
    q, _ = coords.to_inertial(d.qpos, d.qvel)
    for i, s in enumerate(B.SEGMENTS):
        assert q[B.TH][i] == pytest.approx(C.reference_angles(cfg.body)[i])
        assert np.allclose(d.body(s).xmat.reshape(3, 3), np.eye(3)), s


def test_bodies_sites_and_orientations_match_body_py(cfg, model, coords, random_qpos):
    d = mujoco.MjData(model)
    rng = np.random.default_rng(1)
    qpos, qvel = random_qpos(rng, N_RANDOM)
    geom = coords.geom
    for p, v in zip(qpos, qvel):
        d.qpos[:], d.qvel[:] = p, v
        mujoco.mj_forward(model, d)
        q, qd = coords.to_inertial(p, v)
        for i, s in enumerate(B.SEGMENTS):
            xi = d.body(s).xipos
            assert abs(xi[0] - q[B.X][i]) < POS_TOL and abs(xi[2] - q[B.Y][i]) < POS_TOL, s
            R = d.body(s).xmat.reshape(3, 3)       # rotation about +y by theta - theta0
            pitch = math.atan2(R[0, 2], R[0, 0])
            dth = q[B.TH][i] - coords.theta0[i]
            assert abs(math.remainder(pitch - dth, 2 * math.pi)) < POS_TOL, s
        pa, pb = B.joint_points(q, geom)
        assert np.max(np.abs(pa - pb)) < POS_TOL                     # eq. 13 holds
        for j, name in enumerate(B.JOINTS):
            xs = d.site(name).xpos
            assert np.max(np.abs(xs[[0, 2]] - pa[j])) < POS_TOL, name
        pos, _, _ = B.contact_kinematics(q, qd, cfg.body)
        for k, name in enumerate(mjcf.CONTACT_SITES):
            assert np.max(np.abs(d.site(name).xpos[[0, 2]] - pos[k])) < POS_TOL, name


# -- the tree and the gears, read back from the compiled model ---------------------------

def test_angle_matrix_is_the_tree(model):
    """A[i, k] = 1 iff joint k is on the path from the root to segment i, read from the
    compiled model (body_parentid, jnt_bodyid)."""
    A = C.angle_matrix()
    for i, s in enumerate(B.SEGMENTS):
        path, b = set(), model.body(s).id
        while b != 0:
            path |= {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
                     for j in range(model.njnt) if model.jnt_bodyid[j] == b}
            b = model.body_parentid[b]
        expected = [1.0 if name in path else 0.0 for name in C.ANGLE_JOINTS]
        assert list(A[i]) == expected, s


def test_motor_gears_apply_the_torque_map(model, random_qpos):
    """ctrl = e_j on motor j gives the generalized force of the clockwise segment
    torques C[:, j] applied with mj_applyFT (MuJoCo's own Jacobians)."""
    d = mujoco.MjData(model)
    rng = np.random.default_rng(6)
    qpos, _ = random_qpos(rng, 5)
    for p in qpos:
        d.qpos[:] = p
        for j, name in enumerate(B.JOINTS):
            d.ctrl[:] = 0.0
            d.ctrl[model.actuator(name).id] = 1.0
            mujoco.mj_forward(model, d)
            via_ft = np.zeros(model.nv)
            for i, s in enumerate(B.SEGMENTS):
                b = model.body(s).id
                mujoco.mj_applyFT(model, d, np.zeros(3), np.array([0.0, B.JOINT_TORQUE_MAP[i, j], 0.0]),
                                  d.xipos[b], b, via_ft)
            assert np.max(np.abs(d.qfrc_actuator - via_ft)) < 1e-12, name


# -- joint ranges: where eq. 12's elastic limits begin ------------------------------------

def test_joint_ranges_are_where_eq12_limits_begin(cfg, model, coords):
    """Just inside each hinge's range eq. 12 has no elastic term; just outside it has."""
    eps = 1e-6
    zero_rate = np.zeros(B.N_Q)
    for j, name in enumerate(B.JOINTS):
        jnt = model.joint(name)
        assert jnt.limited[0] == 1
        for bound, inward in ((jnt.range[0], +1), (jnt.range[1], -1)):
            for offset, active in ((inward * eps, False), (-inward * eps, True)):
                qpos = np.zeros(C.NQ)
                qpos[jnt.qposadr[0]] = bound + offset
                q, _ = coords.to_inertial(qpos, np.zeros(C.NQ))
                T = passive_torques_q(q, zero_rate, cfg.passive)
                assert (abs(T[j]) > 0) == active, (name, bound, offset, T[j])
    # and the d-ranges they stand for are passive.joint_ranges
    d_lo_hi = joint_ranges(cfg.passive)
    for j, name in enumerate(B.JOINTS):
        ends = []
        for x in model.joint(name).range:
            qpos = np.zeros(C.NQ)
            qpos[model.joint(name).qposadr[0]] = x
            q, _ = coords.to_inertial(qpos, np.zeros(C.NQ))
            ends.append(joint_angles(q[B.TH])[j])
        assert np.allclose(sorted(ends), d_lo_hi[j], atol=1e-12), name


