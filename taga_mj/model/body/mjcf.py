"""The MJCF body (models/taga8.xml) and its scene (models/scene.xml), built with
MuJoCo's model editor (``mujoco.MjSpec``).

Both are built from a :class:`~taga_mj.config.params.Config` by :func:`build_specs`, so
that an override of a body parameter (a mass, a length, a carried load) reaches
MuJoCo exactly as it reaches the reference engine. The committed files are
:func:`build_xml`'s ``spec.to_xml()`` for the "mujoco" configuration
(``scripts/make_models.py``); a test checks that they are up to date. The body's
tree, frames and gears are those of :mod:`taga_mj.model.body.coords`, which also holds the
map between MuJoCo's coordinates and the paper's.

Two compilations. The 'mujoco' mode's limit and contact stiffnesses are scaled by
MuJoCo's constant inverse weights (``dof_invweight0`` of the hinges,
``body_invweight0`` of the feet, at qpos = 0), which exist only once the body is
compiled and do not depend on those stiffnesses. :func:`build_specs` therefore
builds the body, compiles it, reads the weights (:class:`InverseWeights`), sets
the hinges' ``solreflimit`` and the heel/toe-ground pairs' ``solref`` from them,
and :func:`compile_model` compiles the result again.

Two files, one body. The scene's spec is a copy of the body's with the floor,
collision plane, lights, camera, visual settings and contact pairs added.
MjSpec saves no ``<include>``: the parser expands one, and ``to_xml`` writes the
one spec it holds (MuJoCo's doc/programming/modeledit.rst, "Model Encoding &
Saving"); attaching the body's spec to a scene spec would be saved flattened the
same way. So scene.xml carries the body inline instead of including taga8.xml:
both are written from the same spec, a test checks that they compile to the same
body, and scene.xml loads by itself (``python -m mujoco.viewer --mjcf
models/scene.xml``). taga8.xml is the body alone, loadable by itself.

Saved as written. The specs are saved with the compiler's ``savecompiled`` and
``savecanonical`` off: each value as it was set, ``fromto``, ``xyaxes`` and
``motor`` as they were written, rather than what compilation made of them (the
quaternions of a ``fromto`` carry the platform's last bits of sin and cos). Every
number is rounded to :data:`XML_DIGITS` significant digits before it is set
(:func:`_r`), so the committed text does not change with last-bit differences of
the arithmetic that derives it, and the spec compiles to the model its file
compiles to. A saved spec keeps only the comment at the top of a file, so each
file's header says what its elements stand for.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from . import segments as B
from .coords import (QPOS_JOINTS, ROOT_X, ROOT_Y, ROOT_Z, Coordinates, foot_points, joint_gears,
                     standing_height)
from ...files import write_text
from ...config.params import BodyParams, Config, PassiveParams
from .in_step import add_declaration
from .passive import joint_ranges

#: The heel and toe sites and contact spheres, named as body.CONTACTS (F_g1 .. F_g4).
CONTACT_SITES: tuple[str, ...] = B.CONTACTS

# -- drawing (visual only; no effect on the dynamics) ---------------------------

#: Lateral (y) offset of each leg from the midline, for drawing [m]. Planar
#: dynamics about +y do not depend on y positions.
LEG_OFFSET = 0.09
CAPSULE_RADIUS = {"hat": 0.09, "pelvis": 0.07, "thigh": 0.055, "shank": 0.04, "foot": 0.012}
HEAD_RADIUS = 0.1
SITE_SIZE = 0.012
RGBA = {"trunk": (0.75, 0.6, 0.45, 1.0), "right": (0.85, 0.3, 0.25, 1.0),
        "left": (0.25, 0.45, 0.85, 1.0), "contact": (1.0, 0.9, 0.1, 0.6)}

# -- MuJoCo's soft contact and limits (the "mujoco" mode; see models/README.md) --

#: ``reduce="netforce"`` of a contact sensor: the net force of the matching contacts,
#: in the world frame (MuJoCo's mjtConDataField / sensor intprm[1]).
CONTACT_NETFORCE = 3
# The contact spheres' radius is a configuration value (mujoco_contact.radius): the
# collision floor lies that much below the visible floor, so that a sphere touches it
# exactly when its centre (the heel or toe site) reaches the paper's ground y_g.
#: Impedance at the full-strength end of the ramp (solimp[1]). Small, so that
#: MuJoCo's regulariser dominates and the contact acts as a force law
#: f = -(k s^2 r + b s v) with s = d / dmax (see models/README.md); the residual
#: error is of order dmax.
CONTACT_DMAX = 0.002
#: Impedance at zero penetration (solimp[0]): MuJoCo's smallest (mjMINIMP).
CONTACT_DMIN = 1e-4
# The ramp width, Coulomb friction, tangential damping rate and the limits' damping
# width are configuration values (params.MujocoContactParams, group mujoco_contact).
#: impratio: friction rows get a regulariser 1/impratio of the normal row's, so
#: that at full penetration (d = CONTACT_DMAX) friction is about as hard as a
#: rigid constraint.
CONTACT_IMPRATIO = 1.0 / CONTACT_DMAX
#: Joint limits (the "mujoco" mode): impedance (flat below mujoco_contact.limit_width,
#: over which the limit's damping ramps up, standing in for eq. 12's b3 f(excess) w).
LIMIT_DMAX = 0.002
LIMIT_DMIN = 1e-4


# -- numbers ---------------------------------------------------------------------

#: Significant digits of every number set on a spec (and so written to the MJCF).
#: Fewer than float64's 17, so that last-bit differences of sin/cos or of MuJoCo's
#: compiler between platforms do not change the committed text; the paper's values
#: (38, 0.0933, ...) are exact.
XML_DIGITS = 15
#: Significant digits kept of MuJoCo's inverse weights before they scale solref.
INVWEIGHT_DIGITS = 9


def _r(x: float, digits: int = XML_DIGITS) -> float:
    """``x`` rounded to ``digits`` significant digits (and -0.0 to 0.0): the value a
    spec is given."""
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"non-finite number {x} for the MJCF")
    x = float(f"{x:.{digits}g}")
    return 0.0 if x == 0.0 else x


def _v(*xs: float) -> list[float]:
    """Several numbers, each :func:`_r`."""
    return [_r(x) for x in xs]


def _xz(p: np.ndarray, y: float = 0.0) -> list[float]:
    """A paper (x, y) point as MuJoCo (x, y_lateral, z)."""
    return _v(p[0], y, p[1])


def _size(radius: float) -> list[float]:
    """A sphere's or capsule's ``size``: the radius, the rest unused (zero)."""
    return _v(radius, 0.0, 0.0)


# -- the specs --------------------------------------------------------------------

BODY_FILE = "taga8.xml"
SCENE_FILE = "scene.xml"
#: The scene that declares eq. 11 and eq. 12 for ``mj_step`` (:mod:`taga_mj.model.body.in_step`).
PAPER_SCENE_FILE = "scene_paper.xml"

_J = mujoco.mjtJoint
_G = mujoco.mjtGeom
_TRACKCOM = mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM
_FEET = (B.SEGMENTS[B.FOOT_R], B.SEGMENTS[B.FOOT_L])

#: What the body's elements stand for: the top comment of taga8.xml and scene.xml
#: (a saved spec keeps no other comment).
_BODY_NOTES = """\
option: timestep = sim.dt; gravity = body.g along -z. The paper-exact mode of
taga_mj.sim.engines.mujoco disables contact, limit and damper at run time and
applies eq. 11 and eq. 12 itself.
pelvis: planar root at the pelvis centre of mass, x_2 = rootx, y_2 = z0 + rootz,
theta_2 = pi/2 + rooty. Every segment's frame is aligned with the world at its
reference angle (taga_mj.model.body.coords); inertial: the paper's m_i and I_i
about y (x and z equal it; only I_yy enters planar motion). The foot is the
triangle ankle-heel-toe (reading foot_neutral) at the flat-foot angle.
hinges: range = eq. 12's free range of d_j (passive.joint_ranges); damping = b1
(trunk) or b2; for the 'mujoco' mode solreflimit = (-k w, -b W w), w =
dof_invweight0, k = k1 (k2 at the hips), b = b3 (b4 at the knees), W =
mujoco_contact.limit_width = solimplimit[2].
motors: joint torques T_j, extensor positive (eq. 10); gear = the sign of the
hinge in A^T C (coords.joint_gears).
contact spheres (class contact) at heel and toe, for MuJoCo's own soft contact
(the 'mujoco' mode only): no default collisions; scene.xml pairs them with the
ground.
keyframe init: list K, the pelvis and the angles as printed, the rest from eq. 13."""

_SCENE_NOTES = """\
floor: the paper's ground y_g = ground.height, drawn; it takes no part in contact.
ground: the collision plane for MuJoCo's soft contact ('mujoco' mode),
mujoco_contact.radius below y_g, so that a contact sphere touches it when its centre
reaches y_g.
pairs: MuJoCo's soft contact ('mujoco' mode; off in the paper-exact mode).
solref = (-k_g w, -b w), w = body_invweight0 of the foot, b =
mujoco_contact.damping_scale b_g, and small impedance: the normal force approaches
k_g s^2 r + b s v, s the ramp of width solimp[2] = mujoco_contact.ramp_width
(models/README.md)."""


def _comment(*paragraphs: str) -> str:
    """A top comment for ``to_xml``: the paragraphs indented under ``<!--``."""
    lines = "\n".join(paragraphs).splitlines()
    return "\n" + "\n".join(f"  {line}" if line else "" for line in lines) + "\n  "


@dataclass(frozen=True)
class ModelXML:
    """The generated MJCF texts: ``body`` (taga8.xml), ``scene`` (scene.xml) and
    ``paper`` (scene_paper.xml)."""

    body: str
    scene: str
    paper: str


@dataclass(frozen=True)
class ModelSpecs:
    """The body's spec (taga8.xml), the scene's (scene.xml: the body and its scene) and
    the paper scene's (scene_paper.xml: the scene declaring eq. 11 and eq. 12 for
    ``mj_step``, :mod:`taga_mj.model.body.in_step`)."""

    body: mujoco.MjSpec
    scene: mujoco.MjSpec
    paper: mujoco.MjSpec


@dataclass(frozen=True)
class InverseWeights:
    """MuJoCo's constant inverse weights at qpos = 0, to :data:`INVWEIGHT_DIGITS`:
    ``foot``, the translational ``body_invweight0`` of the feet (their mean), and
    ``hinge``, the ``dof_invweight0`` of each joint of
    :data:`taga_mj.model.body.segments.JOINTS`."""

    foot: float
    hinge: dict[str, float]

    @classmethod
    def of(cls, m: mujoco.MjModel) -> InverseWeights:
        foot = np.mean([m.body_invweight0[m.body(f).id, 0] for f in _FEET])
        return cls(_r(foot, INVWEIGHT_DIGITS),
                   {j: _r(m.dof_invweight0[m.joint(j).dofadr[0]], INVWEIGHT_DIGITS)
                    for j in B.JOINTS})


def _segment_frames(body: BodyParams) -> dict[str, dict[str, np.ndarray]]:
    """Per segment, in its own frame (paper x, y at the reference angle): 'pos' of the
    frame in the parent frame, 'com', 'distal' (the next joint), as (2,) arrays."""
    z = np.zeros(2)
    down = lambda length: np.array([0.0, -length])   # the axis u(pi/2) is straight down
    fp = foot_points(body)
    return {
        "pelvis": {"pos": np.array([0.0, standing_height(body)]), "com": z,
                   "top": -down(body.l_p), "distal": down(body.l_p)},
        "hat": {"pos": -down(body.l_p), "com": -down(body.l_H2),
                "top": -down(body.l_H2 + body.l_H1)},
        "thigh": {"pos": down(body.l_p), "com": down(body.l_t), "distal": down(2 * body.l_t)},
        "shank": {"pos": down(2 * body.l_t), "com": down(body.l_s), "distal": down(2 * body.l_s)},
        "foot": {"pos": down(2 * body.l_s), "com": fp["com"], "heel": fp["heel"], "toe": fp["toe"]},
    }


def _hinge_terms(p: PassiveParams, joint: str) -> tuple[float, float, float]:
    """Eq. 12's terms that the MJCF carries for ``joint``: its linear viscosity (the
    joint's ``damping``), and the stiffness and damping of its elastic limits (the
    'mujoco' mode's ``solreflimit``): (b1, k1, b3) at the trunk, (b2, k2, b3) at the
    hips, (b2, k1, b4) at the knees, (b2, k1, b3) at the ankles."""
    kind = joint.split("_")[0]
    return {"trunk": (p.b1, p.k1, p.b3), "hip": (p.b2, p.k2, p.b3),
            "knee": (p.b2, p.k1, p.b4), "ankle": (p.b2, p.k1, p.b3)}[kind]


def _body_spec(cfg: Config) -> mujoco.MjSpec:
    """The body (taga8.xml) for ``cfg``, without the hinges' ``solreflimit``, which
    needs the compiled body (:func:`set_limit_solref`)."""
    body = cfg.body
    coords = Coordinates(body)
    gears = joint_gears()
    fr = _segment_frames(body)
    ranges = coords.hinge_ranges(joint_ranges(cfg.passive))

    spec = mujoco.MjSpec()
    spec.modelname = "taga8"
    spec.comment = _comment(
        "Taga (1995) eight-segment planar body, generated by scripts/make_models.py",
        f"from taga_mj.config.params (config '{cfg.name}') with mujoco.MjSpec",
        "(taga_mj.model.body.mjcf); do not edit by hand. Departures from the paper:",
        "models/README.md.", "", _BODY_NOTES)
    c = spec.compiler
    c.degree = False                                        # angle="radian"
    c.autolimits = True
    c.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    c.savecompiled = False                                  # saved as written (see above)
    c.savecanonical = False
    o = spec.option
    o.timestep = _r(cfg.sim.dt)
    o.gravity = _v(0.0, 0.0, -body.g)
    o.integrator = mujoco.mjtIntegrator.mjINT_RK4
    o.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    o.impratio = _r(CONTACT_IMPRATIO)

    d = spec.add_default("taga8", spec.default)             # a child class copies its parent
    d.joint.type = _J.mjJNT_HINGE
    d.joint.axis = [0.0, 1.0, 0.0]
    d.joint.armature = 0.0
    d.joint.damping = [0.0, 0.0, 0.0]          # MuJoCo 4: linear, quadratic, cubic
    d.joint.solimp_limit = _v(LIMIT_DMIN, LIMIT_DMAX, cfg.mujoco_contact.limit_width, 0.5, 1.0)
    d.geom.type = _G.mjGEOM_CAPSULE
    d.geom.contype, d.geom.conaffinity, d.geom.group = 0, 0, 1
    d.site.size = [_r(SITE_SIZE), *d.site.size[1:]]
    d.site.group = 2
    d.site.rgba = [1.0, 1.0, 1.0, 0.8]
    d.actuator.set_to_motor()
    d.actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
    contact = spec.add_default("contact", d)
    contact.geom.type = _G.mjGEOM_SPHERE
    contact.geom.size = _size(cfg.mujoco_contact.radius)
    contact.geom.group = 3
    contact.geom.rgba = RGBA["contact"]

    def joint(parent: mujoco.MjsBody, name: str) -> None:
        lo, hi = ranges[B.JOINTS.index(name)]
        parent.add_joint(name=name, range=_v(lo, hi),
                         damping=_v(_hinge_terms(cfg.passive, name)[0], 0.0, 0.0))

    def capsule(parent: mujoco.MjsBody, name: str, a: np.ndarray, b: np.ndarray, radius: float,
                rgba: tuple[float, ...], y: float = 0.0) -> None:
        parent.add_geom(name=name, fromto=_xz(a, y) + _xz(b, y), size=_size(radius), rgba=rgba)

    def inertial(b: mujoco.MjsBody, com: np.ndarray, m: float, inertia: float) -> None:
        b.explicitinertial = True
        b.ipos, b.mass, b.inertia = _xz(com), _r(m), _v(inertia, inertia, inertia)

    pel = spec.worldbody.add_body(name="pelvis", pos=_xz(fr["pelvis"]["pos"]), childclass="taga8")
    pel.add_joint(name=ROOT_X, type=_J.mjJNT_SLIDE, axis=[1.0, 0.0, 0.0],
                  limited=mujoco.mjtLimited.mjLIMITED_FALSE)
    pel.add_joint(name=ROOT_Z, type=_J.mjJNT_SLIDE, axis=[0.0, 0.0, 1.0],
                  limited=mujoco.mjtLimited.mjLIMITED_FALSE)
    pel.add_joint(name=ROOT_Y, limited=mujoco.mjtLimited.mjLIMITED_FALSE)
    inertial(pel, fr["pelvis"]["com"], body.m_p, body.I_p)
    capsule(pel, "pelvis", fr["pelvis"]["top"], fr["pelvis"]["distal"], CAPSULE_RADIUS["pelvis"],
            RGBA["trunk"])
    pel.add_geom(name="hip_bar", fromto=_xz(fr["pelvis"]["distal"], -LEG_OFFSET)
                 + _xz(fr["pelvis"]["distal"], LEG_OFFSET),
                 size=_size(CAPSULE_RADIUS["pelvis"] * 0.7), rgba=RGBA["trunk"])
    pel.add_site(name="pelvis_com", pos=_xz(fr["pelvis"]["com"]))

    hat = pel.add_body(name="hat", pos=_xz(fr["hat"]["pos"]))
    joint(hat, "trunk")
    inertial(hat, fr["hat"]["com"], body.m_H, body.I_H)
    capsule(hat, "hat", np.zeros(2), fr["hat"]["top"], CAPSULE_RADIUS["hat"], RGBA["trunk"])
    hat.add_geom(name="head", type=_G.mjGEOM_SPHERE, pos=_xz(fr["hat"]["top"]),
                 size=_size(HEAD_RADIUS), rgba=RGBA["trunk"])
    hat.add_site(name="trunk")

    for side, y in (("r", -LEG_OFFSET), ("l", LEG_OFFSET)):
        col = RGBA["right" if side == "r" else "left"]
        th = pel.add_body(name=f"thigh_{side}", pos=_xz(fr["thigh"]["pos"], y))
        joint(th, f"hip_{side}")
        inertial(th, fr["thigh"]["com"], body.m_t, body.I_t)
        capsule(th, f"thigh_{side}", np.zeros(2), fr["thigh"]["distal"], CAPSULE_RADIUS["thigh"], col)
        th.add_site(name=f"hip_{side}")
        sh = th.add_body(name=f"shank_{side}", pos=_xz(fr["shank"]["pos"]))
        joint(sh, f"knee_{side}")
        inertial(sh, fr["shank"]["com"], body.m_s, body.I_s)
        capsule(sh, f"shank_{side}", np.zeros(2), fr["shank"]["distal"], CAPSULE_RADIUS["shank"], col)
        sh.add_site(name=f"knee_{side}")
        ft = sh.add_body(name=f"foot_{side}", pos=_xz(fr["foot"]["pos"]))
        joint(ft, f"ankle_{side}")
        inertial(ft, fr["foot"]["com"], body.m_f, body.I_f)
        heel, toe, zero = fr["foot"]["heel"], fr["foot"]["toe"], np.zeros(2)
        capsule(ft, f"foot_{side}_back", zero, heel, CAPSULE_RADIUS["foot"], col)
        capsule(ft, f"foot_{side}_sole", heel, toe, CAPSULE_RADIUS["foot"], col)
        capsule(ft, f"foot_{side}_front", toe, zero, CAPSULE_RADIUS["foot"], col)
        ft.add_site(name=f"ankle_{side}")
        ft.add_site(name=f"heel_{side}", pos=_xz(heel))
        ft.add_site(name=f"toe_{side}", pos=_xz(toe))
        ft.add_geom(contact, name=f"heel_{side}", pos=_xz(heel))
        ft.add_geom(contact, name=f"toe_{side}", pos=_xz(toe))

    for j, name in enumerate(B.JOINTS):
        a = spec.add_actuator(d, name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.set_to_motor()
        a.gear = _v(gears[j], 0.0, 0.0, 0.0, 0.0, 0.0)

    spec.add_sensor(name="cog", type=mujoco.mjtSensor.mjSENS_SUBTREECOM,
                    objtype=mujoco.mjtObj.mjOBJ_BODY, objname="pelvis")
    for s in CONTACT_SITES:
        spec.add_sensor(name=s, type=mujoco.mjtSensor.mjSENS_FRAMEPOS,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname=s)
    for name in B.JOINTS:          # the limit's torque on each hinge (the "mujoco" mode)
        spec.add_sensor(name=f"limit_{name}", type=mujoco.mjtSensor.mjSENS_JOINTLIMITFRC,
                        objtype=mujoco.mjtObj.mjOBJ_JOINT, objname=name)

    q0, qd0 = B.initial_state(cfg, coords.geom)
    qpos0, qvel0 = coords.from_inertial(q0, qd0)
    spec.add_key(name="init", qpos=_v(*qpos0), qvel=_v(*qvel0))
    return spec


def set_limit_solref(spec: mujoco.MjSpec, cfg: Config, w: InverseWeights) -> None:
    """Each hinge's ``solreflimit`` for MuJoCo's limits (the 'mujoco' mode): in the
    direct format (-k w, -b W w), so that beyond the range the limit acts as eq. 12's
    elastic term k f(excess) and, over the impedance ramp of width W =
    ``mujoco_contact.limit_width``, as its damping b f(excess) w (models/README.md).
    w = ``dof_invweight0`` of the hinge; k and b per :func:`_hinge_terms`."""
    width = cfg.mujoco_contact.limit_width
    for name in B.JOINTS:
        _, k, b = _hinge_terms(cfg.passive, name)
        spec.joint(name).solref_limit = _v(-k * w.hinge[name], -b * width * w.hinge[name])


def add_contact_pair(spec: mujoco.MjSpec, cfg: Config, invweight: float, name: str,
                     geom1: str, geom2: str) -> mujoco.MjsPair:
    """A heel/toe-ground ``<pair>`` for MuJoCo's soft contact, added to ``spec``.

    ``invweight`` is MuJoCo's constant inverse weight of the contacting body
    (``body_invweight0``), which its constraint regulariser uses: with impedance
    d << 1 the normal force is f = (stiffness s^2 r + damping s v) / invweight,
    s = d / dmax ramping over ``mujoco_contact.ramp_width``; so the direct-format
    solref = (-k_g invweight, -b invweight) gives k_g s^2 r + b s v with
    b = ``mujoco_contact.damping_scale`` b_g (models/README.md). Friction: Coulomb
    ``mujoco_contact.friction``, tangential velocity damped at
    ``mujoco_contact.friction_damping`` (1/s) or, where that is 0,
    ``mujoco_contact.friction_rate / dt`` (a rate per step, so the model changes with
    the step).
    """
    g, mc = cfg.ground, cfg.mujoco_contact
    rate = mc.friction_damping if mc.friction_damping > 0.0 else mc.friction_rate / cfg.sim.dt
    fr_damp = rate * CONTACT_DMAX                               # B = damping / dmax
    return spec.add_pair(
        name=name, geomname1=geom1, geomname2=geom2, condim=3,
        friction=_v(mc.friction, mc.friction, 0.005, 1e-4, 1e-4),
        solref=_v(-g.k_g * invweight, -mc.damping_scale * g.b_g * invweight),
        solreffriction=_v(-1.0, -fr_damp),
        solimp=_v(CONTACT_DMIN, CONTACT_DMAX, mc.ramp_width, 0.5, 1.0))


def _add_scene(spec: mujoco.MjSpec, cfg: Config, w: InverseWeights) -> None:
    """Turn the body's spec into the scene: floor, collision plane, lights, the
    tracking camera ``side``, visual settings, and the heel/toe-ground pairs."""
    h = cfg.ground.height   # the floor is drawn flat at the base height of any terrain
    spec.modelname = "taga8 scene"
    spec.comment = _comment(
        "Taga (1995) eight-segment planar body in its scene, generated by",
        f"scripts/make_models.py (config '{cfg.name}') with mujoco.MjSpec",
        "(taga_mj.model.body.mjcf); do not edit by hand. The body is that of taga8.xml,",
        "from the same spec: MjSpec writes no <include>. Departures from the paper:",
        "models/README.md.", "",
        _SCENE_NOTES, _BODY_NOTES)
    spec.stat.center = [0.0, 0.0, 0.9]
    spec.stat.extent = 2.0
    gl = spec.visual.global_
    gl.offwidth, gl.offheight, gl.azimuth, gl.elevation = 1920, 1080, 90.0, -10.0
    hl = spec.visual.headlight
    hl.ambient, hl.diffuse, hl.specular = [0.3, 0.3, 0.3], [0.6, 0.6, 0.6], [0.0, 0.0, 0.0]
    T = mujoco.mjtTexture
    spec.add_texture(name="grid", type=T.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
                     rgb1=[0.2, 0.3, 0.4], rgb2=[0.3, 0.4, 0.5], width=512, height=512,
                     mark=mujoco.mjtMark.mjMARK_EDGE, markrgb=[0.6, 0.6, 0.6])
    spec.add_texture(name="sky", type=T.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=[0.4, 0.6, 0.8],
                     rgb2=[0.0, 0.0, 0.0], width=512, height=512)
    grid = spec.add_material(name="grid", texrepeat=[1.0, 1.0], texuniform=True, reflectance=0.1)
    grid.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"

    world = spec.worldbody
    world.add_light(name="sun", pos=[0.0, 0.0, 5.0], dir=[0.0, 0.0, -1.0],
                    type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    world.add_light(name="spot", mode=_TRACKCOM, pos=[0.0, -3.0, 4.0], dir=[0.0, 1.0, -1.0],
                    diffuse=[0.6, 0.6, 0.6])
    world.add_geom(name="floor", type=_G.mjGEOM_PLANE, size=[0.0, 0.0, 0.05], pos=_v(0.0, 0.0, h),
                   material="grid", contype=0, conaffinity=0, group=0)
    world.add_geom(name="ground", type=_G.mjGEOM_PLANE, size=[0.0, 0.0, 0.05],
                   pos=_v(0.0, 0.0, h - cfg.mujoco_contact.radius), contype=1, conaffinity=0, group=3,
                   rgba=[0.5, 0.5, 0.5, 0.3])
    cam = world.add_camera(name="side", mode=_TRACKCOM, pos=[0.0, -3.5, 0.9], fovy=40.0)
    cam.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
    cam.alt.xyaxes = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0]
    for s in CONTACT_SITES:
        add_contact_pair(spec, cfg, w.foot, s, "ground", s)
    for s in CONTACT_SITES:        # the ground's force on each heel and toe, world frame
        spec.add_sensor(name=f"grf_{s}", type=mujoco.mjtSensor.mjSENS_CONTACT,
                        objtype=mujoco.mjtObj.mjOBJ_GEOM, objname="ground",
                        reftype=mujoco.mjtObj.mjOBJ_GEOM, refname=s,
                        intprm=[1 << int(mujoco.mjtConDataField.mjCONDATA_FORCE),
                                CONTACT_NETFORCE, 1])


def build_specs(cfg: Config) -> ModelSpecs:
    """The body's and the scene's specs for ``cfg`` (see the module docstring): the
    body compiled once for MuJoCo's inverse weights, which then scale the limits'
    and the pairs' solref."""
    body = _body_spec(cfg)
    w = InverseWeights.of(body.compile())
    set_limit_solref(body, cfg, w)
    scene = body.copy()
    _add_scene(scene, cfg, w)
    paper = scene.copy()
    _add_paper_forces(paper, cfg)
    return ModelSpecs(body, scene, paper)


_PAPER_NOTES = """\
This scene carries the paper's ground (eq. 11, latched rest points, the terrain
y_g(x)) and passive joint torques (eq. 12) inside mj_step, as two MuJoCo callbacks
that taga-mj compiles and installs (taga_mj.model.body.in_step.install; without
them nothing holds the body up):
  import mujoco; from taga_mj.model.body import in_step
  m = mujoco.MjModel.from_xml_path("models/scene_paper.xml"); in_step.install(m)
  d = mujoco.MjData(m); mujoco.mj_step(m, d)        # eq. 11 and eq. 12 included
custom numeric taga_paper_forces: their parameters and the coordinate map
(in_step.DECL); size nuserdata: the latches and work arrays (in_step.USER);
sensor eq11_latch (user, position stage): the latches are updated at the start
of each step, held over its RK4 stages; option: RK4, MuJoCo's contact and
limits disabled, joint damping zero (eq. 12 replaces them); the contact pairs
stay but do not act. The joint torques of the controller go on the motors
(ctrl, extensor positive)."""


def _add_paper_forces(spec: mujoco.MjSpec, cfg: Config) -> None:
    """Turn the scene's spec into the paper scene: eq. 11 and eq. 12 declared for
    ``mj_step`` (:func:`taga_mj.model.body.in_step.add_declaration`), RK4."""
    spec.modelname = "taga8 paper scene"
    spec.comment = _comment(
        "Taga (1995) eight-segment planar body in its scene, with the paper's ground",
        "and passive joints inside mj_step; generated by scripts/make_models.py",
        f"(config '{cfg.name}') with mujoco.MjSpec (taga_mj.model.body.mjcf); do not",
        "edit by hand. Departures from the paper: models/README.md.", "",
        _PAPER_NOTES, _SCENE_NOTES, _BODY_NOTES)
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    add_declaration(spec, cfg)


def build_xml(cfg: Config) -> ModelXML:
    """The MJCF texts for ``cfg``: ``to_xml()`` of :func:`build_specs`."""
    specs = build_specs(cfg)
    return ModelXML(specs.body.to_xml(), specs.scene.to_xml(), specs.paper.to_xml())


def compile_model(spec: mujoco.MjSpec) -> mujoco.MjModel:
    """Compile ``spec`` and check that the joint order is the one
    :class:`~taga_mj.model.body.coords.Coordinates` assumes."""
    m = spec.compile()
    for k, name in enumerate(QPOS_JOINTS):
        j = m.joint(name)
        if j.qposadr[0] != k or j.dofadr[0] != k:
            raise RuntimeError(f"joint {name} compiled at qpos {j.qposadr[0]}, expected {k}: "
                               "coords.QPOS_JOINTS and the tree in mjcf._body_spec disagree")
    return m


def load_model(cfg: Config) -> mujoco.MjModel:
    """The compiled scene (the body and its scene) for ``cfg``."""
    return compile_model(build_specs(cfg).scene)


def write_models(cfg: Config, directory: str | Path) -> tuple[Path, Path, Path]:
    """Write taga8.xml, scene.xml and scene_paper.xml for ``cfg`` into ``directory``
    (each atomically)."""
    directory = Path(directory)
    xml = build_xml(cfg)
    paths = (directory / BODY_FILE, directory / SCENE_FILE, directory / PAPER_SCENE_FILE)
    for path, text in zip(paths, (xml.body, xml.scene, xml.paper)):
        write_text(path, text)
    return paths
