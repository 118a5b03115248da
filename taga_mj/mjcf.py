"""The MJCF body (models/taga8.xml) and its scene (models/scene.xml).

Both XML files are *generated* from a :class:`~taga_mj.params.Config` by
:func:`build_xml`, so that an override of a body parameter (a mass, a length, a
carried load) reaches MuJoCo exactly as it reaches the reference engine. The
committed files are the output for the paper's configuration
(``scripts/make_models.py``); a test checks that they are up to date.

The body's tree, frames and gears are those of :mod:`taga_mj.coords`, which
also holds the map between MuJoCo's coordinates and the paper's.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from . import body as B
from .coords import (QPOS_JOINTS, ROOT_X, ROOT_Y, ROOT_Z, Coordinates, foot_points,
                     joint_gears, standing_height)
from .files import write_text
from .params import BodyParams, Config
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
RGBA = {"trunk": "0.75 0.6 0.45 1", "right": "0.85 0.3 0.25 1", "left": "0.25 0.45 0.85 1",
        "contact": "1 0.9 0.1 0.6"}

# -- MuJoCo's soft contact and limits (the "mujoco" mode; see models/README.md) --

#: Radius of the heel and toe contact spheres [m]. The collision floor lies this
#: much below the visible floor, so that a sphere touches it exactly when its
#: centre (the heel or toe site) reaches the paper's ground y_g.
CONTACT_RADIUS = 0.005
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


# -- the XML ---------------------------------------------------------------------

#: Significant digits of the numbers written to the MJCF. Fewer than float64's 17,
#: so that last-bit differences of sin/cos or of MuJoCo's compiler between platforms
#: do not change the committed text; the paper's values (38, 0.0933, ...) are exact.
XML_DIGITS = 15
#: Significant digits kept of MuJoCo's inverse weights before they scale solref.
INVWEIGHT_DIGITS = 9


def _f(x: float) -> str:
    """A float for the MJCF, to :data:`XML_DIGITS` significant digits."""
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"non-finite number {x} in the MJCF")
    x = float(f"{x:.{XML_DIGITS}g}")
    return repr(0.0 if x == 0.0 else x)


def _v(*xs: float) -> str:
    return " ".join(_f(x) for x in xs)


def _xz(p: np.ndarray, y: float = 0.0) -> str:
    """A paper (x, y) point as MuJoCo (x, y_lateral, z)."""
    return _v(p[0], y, p[1])


@dataclass(frozen=True)
class ModelXML:
    """The generated MJCF texts: ``body`` (taga8.xml) and ``scene`` (scene.xml)."""

    body: str
    scene: str


BODY_FILE = "taga8.xml"
SCENE_FILE = "scene.xml"


def _sub(parent: ET.Element, tag: str, **attrs: str) -> ET.Element:
    return ET.SubElement(parent, tag, {k.rstrip("_"): v for k, v in attrs.items()})


def _comment(parent: ET.Element, text: str) -> None:
    parent.append(ET.Comment(f" {text} "))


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


def contact_pair_attributes(cfg: Config, invweight: float) -> dict[str, str]:
    """MJCF attributes of a heel/toe-ground ``<pair>`` for MuJoCo's soft contact.

    ``invweight`` is MuJoCo's constant inverse weight of the contacting body
    (``body_invweight0``), which its constraint regulariser uses: with impedance
    d << 1 the normal force is f = (stiffness s^2 r + damping s v) / invweight,
    s = d / dmax ramping over ``mujoco_contact.ramp_width``; so the direct-format
    solref = (-k_g invweight, -b invweight) gives k_g s^2 r + b s v with
    b = ``mujoco_contact.damping_scale`` b_g (models/README.md). Friction: Coulomb
    ``mujoco_contact.friction``, tangential velocity damped at
    ``mujoco_contact.friction_rate / dt``.
    """
    g, mc = cfg.ground, cfg.mujoco_contact
    fr_damp = mc.friction_rate / cfg.sim.dt * CONTACT_DMAX      # B = damping / dmax
    return {
        "condim": "3",
        "friction": _v(mc.friction, mc.friction, 0.005, 1e-4, 1e-4),
        "solref": _v(-g.k_g * invweight, -mc.damping_scale * g.b_g * invweight),
        "solreffriction": _v(-1.0, -fr_damp),
        "solimp": _v(CONTACT_DMIN, CONTACT_DMAX, mc.ramp_width, 0.5, 1),
    }


def _body_xml(cfg: Config, hinge_invweight: dict[str, float]) -> str:
    body = cfg.body
    geom = B.Geometry.from_params(body)
    coords = Coordinates(body)
    gears = joint_gears()
    frames = _segment_frames(body)
    ranges = coords.hinge_ranges(joint_ranges(cfg.passive))
    p = cfg.passive
    # eq. 12's linear viscosity of each joint, and its elastic-limit stiffness and
    # limit damping (b3 or, for the knee, b4) for the "mujoco" mode.
    lin_visc = {"trunk": p.b1, "hip": p.b2, "knee": p.b2, "ankle": p.b2}
    lim_k = {"trunk": p.k1, "hip": p.k2, "knee": p.k1, "ankle": p.k1}
    lim_b = {"trunk": p.b3, "hip": p.b3, "knee": p.b4, "ankle": p.b3}

    root = ET.Element("mujoco", model="taga8")
    _comment(root, "Taga (1995) eight-segment planar body, generated by scripts/make_models.py "
                   f"from taga_mj.params (config '{cfg.name}'); do not edit by hand. "
                   "Departures from the paper: models/README.md.")
    _sub(root, "compiler", angle="radian", autolimits="true", inertiafromgeom="false")
    _comment(root, "timestep = sim.dt; gravity = body.g along -z. The paper-exact mode of "
                   "taga_mj.mj_engine disables contact, limit and damper at run time and applies "
                   "eq. 11 and eq. 12 itself.")
    _sub(root, "option", timestep=_f(cfg.sim.dt), gravity=_v(0, 0, -body.g), integrator="RK4",
         cone="elliptic", impratio=_f(CONTACT_IMPRATIO))

    default = _sub(root, "default")
    d = _sub(default, "default", class_="taga8")
    _sub(d, "joint", type="hinge", axis="0 1 0", armature="0", damping="0",
         solimplimit=_v(LIMIT_DMIN, LIMIT_DMAX, cfg.mujoco_contact.limit_width, 0.5, 1))
    _sub(d, "geom", contype="0", conaffinity="0", group="1", type="capsule")
    _sub(d, "site", size=_f(SITE_SIZE), group="2", rgba="1 1 1 0.8")
    _sub(d, "motor", ctrllimited="false")
    dc = _sub(d, "default", class_="contact")
    _comment(dc, "contact spheres: no default collisions; scene.xml pairs them with the ground")
    _sub(dc, "geom", type="sphere", size=_f(CONTACT_RADIUS), contype="0", conaffinity="0",
         group="3", rgba=RGBA["contact"])

    world = _sub(root, "worldbody")
    fr = frames

    def joint(parent: ET.Element, name: str, kind: str) -> None:
        j = B.JOINTS.index(name)
        lo, hi = ranges[j]
        w = hinge_invweight[name]
        _comment(parent, f"range = eq. 12 free range of d_{j + 1} (passive.joint_ranges); "
                         f"damping = {'b1' if kind == 'trunk' else 'b2'}; limit k = "
                         f"{'k2' if kind == 'hip' else 'k1'}")
        _sub(parent, "joint", name=name, range=_v(lo, hi), damping=_f(lin_visc[kind]),
             solreflimit=_v(-lim_k[kind] * w, -lim_b[kind] * cfg.mujoco_contact.limit_width * w))

    def capsule(parent: ET.Element, name: str, a: np.ndarray, b: np.ndarray, radius: float,
                rgba: str, y: float = 0.0) -> None:
        _sub(parent, "geom", name=name, fromto=f"{_xz(a, y)} {_xz(b, y)}", size=_f(radius),
             rgba=rgba)

    def inertial(parent: ET.Element, com: np.ndarray, m: float, inertia: float, sym: str) -> None:
        _comment(parent, f"mass m_{sym}, inertia I_{sym} about y (x and z equal it; only I_yy "
                         "enters planar motion)")
        _sub(parent, "inertial", pos=_xz(com), mass=_f(m), diaginertia=_v(inertia, inertia, inertia))

    pel = _sub(world, "body", name="pelvis", pos=_xz(fr["pelvis"]["pos"]), childclass="taga8")
    _comment(pel, "planar root at the pelvis centre of mass: x_2 = rootx, y_2 = z0 + rootz, "
                  "theta_2 = pi/2 + rooty")
    _sub(pel, "joint", name=ROOT_X, type="slide", axis="1 0 0", limited="false")
    _sub(pel, "joint", name=ROOT_Z, type="slide", axis="0 0 1", limited="false")
    _sub(pel, "joint", name=ROOT_Y, type="hinge", axis="0 1 0", limited="false")
    inertial(pel, fr["pelvis"]["com"], body.m_p, body.I_p, "p")
    capsule(pel, "pelvis", fr["pelvis"]["top"], fr["pelvis"]["distal"], CAPSULE_RADIUS["pelvis"],
            RGBA["trunk"])
    _sub(pel, "geom", name="hip_bar", fromto=f"{_xz(fr['pelvis']['distal'], -LEG_OFFSET)} "
                                             f"{_xz(fr['pelvis']['distal'], LEG_OFFSET)}",
         size=_f(CAPSULE_RADIUS["pelvis"] * 0.7), rgba=RGBA["trunk"])
    _sub(pel, "site", name="pelvis_com", pos=_xz(fr["pelvis"]["com"]))

    hat = _sub(pel, "body", name="hat", pos=_xz(fr["hat"]["pos"]))
    joint(hat, "trunk", "trunk")
    inertial(hat, fr["hat"]["com"], body.m_H, body.I_H, "H")
    capsule(hat, "hat", np.zeros(2), fr["hat"]["top"], CAPSULE_RADIUS["hat"], RGBA["trunk"])
    _sub(hat, "geom", name="head", type="sphere", pos=_xz(fr["hat"]["top"]),
         size=_f(HEAD_RADIUS), rgba=RGBA["trunk"])
    _sub(hat, "site", name="trunk")

    for side, y in (("r", -LEG_OFFSET), ("l", LEG_OFFSET)):
        col = RGBA["right" if side == "r" else "left"]
        th = _sub(pel, "body", name=f"thigh_{side}", pos=_xz(fr["thigh"]["pos"], y))
        joint(th, f"hip_{side}", "hip")
        inertial(th, fr["thigh"]["com"], body.m_t, body.I_t, "t")
        capsule(th, f"thigh_{side}", np.zeros(2), fr["thigh"]["distal"], CAPSULE_RADIUS["thigh"], col)
        _sub(th, "site", name=f"hip_{side}")
        sh = _sub(th, "body", name=f"shank_{side}", pos=_xz(fr["shank"]["pos"]))
        joint(sh, f"knee_{side}", "knee")
        inertial(sh, fr["shank"]["com"], body.m_s, body.I_s, "s")
        capsule(sh, f"shank_{side}", np.zeros(2), fr["shank"]["distal"], CAPSULE_RADIUS["shank"], col)
        _sub(sh, "site", name=f"knee_{side}")
        ft = _sub(sh, "body", name=f"foot_{side}", pos=_xz(fr["foot"]["pos"]))
        joint(ft, f"ankle_{side}", "ankle")
        inertial(ft, fr["foot"]["com"], body.m_f, body.I_f, "f")
        _comment(ft, "foot triangle ankle-heel-toe (ERRATA 11) at the flat-foot angle")
        heel, toe, zero = fr["foot"]["heel"], fr["foot"]["toe"], np.zeros(2)
        capsule(ft, f"foot_{side}_back", zero, heel, CAPSULE_RADIUS["foot"], col)
        capsule(ft, f"foot_{side}_sole", heel, toe, CAPSULE_RADIUS["foot"], col)
        capsule(ft, f"foot_{side}_front", toe, zero, CAPSULE_RADIUS["foot"], col)
        _sub(ft, "site", name=f"ankle_{side}")
        _sub(ft, "site", name=f"heel_{side}", pos=_xz(heel))
        _sub(ft, "site", name=f"toe_{side}", pos=_xz(toe))
        _comment(ft, "contact spheres for MuJoCo's own soft contact (the 'mujoco' mode only)")
        _sub(ft, "geom", name=f"heel_{side}", class_="contact", pos=_xz(heel))
        _sub(ft, "geom", name=f"toe_{side}", class_="contact", pos=_xz(toe))

    act = _sub(root, "actuator")
    _comment(act, "joint torques T_j, extensor positive (eq. 10); gear = sign of the hinge "
                  "in A^T C (coords.joint_gears)")
    for j, name in enumerate(B.JOINTS):
        _sub(act, "motor", name=name, joint=name, gear=_f(gears[j]), class_="taga8")

    sens = _sub(root, "sensor")
    _sub(sens, "subtreecom", name="cog", body="pelvis")
    for s in CONTACT_SITES:
        _sub(sens, "framepos", name=s, objtype="site", objname=s)

    key = _sub(root, "keyframe")
    q0, qd0 = B.initial_state(cfg, geom)
    qpos0, qvel0 = coords.from_inertial(q0, qd0)
    _comment(key, "list K: pelvis and angles as printed, the rest from eq. 13")
    _sub(key, "key", name="init", qpos=_v(*qpos0), qvel=_v(*qvel0))
    return _to_text(root)


def _scene_xml(cfg: Config, foot_invweight: float) -> str:
    h = cfg.ground.height   # the floor is drawn flat at the base height of any terrain
    root = ET.Element("mujoco", model="taga8 scene")
    _comment(root, "generated by scripts/make_models.py; do not edit by hand")
    _sub(root, "include", file=BODY_FILE)
    _sub(root, "statistic", center="0 0 0.9", extent="2")
    vis = _sub(root, "visual")
    _sub(vis, "global", offwidth="1920", offheight="1080", azimuth="90", elevation="-10")
    _sub(vis, "headlight", ambient="0.3 0.3 0.3", diffuse="0.6 0.6 0.6", specular="0 0 0")
    asset = _sub(root, "asset")
    _sub(asset, "texture", name="grid", type="2d", builtin="checker", rgb1="0.2 0.3 0.4",
         rgb2="0.3 0.4 0.5", width="512", height="512", mark="edge", markrgb="0.6 0.6 0.6")
    _sub(asset, "texture", name="sky", type="skybox", builtin="gradient", rgb1="0.4 0.6 0.8",
         rgb2="0 0 0", width="512", height="512")
    _sub(asset, "material", name="grid", texture="grid", texrepeat="1 1", texuniform="true",
         reflectance="0.1")
    world = _sub(root, "worldbody")
    _sub(world, "light", name="sun", pos="0 0 5", dir="0 0 -1", directional="true")
    _sub(world, "light", name="spot", mode="trackcom", pos="0 -3 4", dir="0 1 -1",
         diffuse="0.6 0.6 0.6")
    _comment(world, "the paper's ground y_g = ground.height, drawn; it takes no part in contact")
    _sub(world, "geom", name="floor", type="plane", size="0 0 0.05", pos=_v(0, 0, h),
         material="grid", contype="0", conaffinity="0", group="0")
    _comment(world, "collision floor for MuJoCo's soft contact ('mujoco' mode), CONTACT_RADIUS "
                    "below y_g so that a contact sphere touches it when its centre reaches y_g")
    _sub(world, "geom", name="ground", type="plane", size="0 0 0.05",
         pos=_v(0, 0, h - CONTACT_RADIUS), contype="1", conaffinity="0", group="3",
         rgba="0.5 0.5 0.5 0.3")
    _sub(world, "camera", name="side", mode="trackcom", pos="0 -3.5 0.9", xyaxes="1 0 0 0 0 1",
         fovy="40")
    contact = _sub(root, "contact")
    _comment(contact, "MuJoCo's soft contact ('mujoco' mode; off in the paper-exact mode). "
                      "solref = (-k_g w, -b_g w), w = body_invweight0 of the foot, and small "
                      "impedance: the normal force approaches k_g s^2 r + b_g s v, s the ramp of "
                      "width solimp[2] = 1 cm (models/README.md)")
    for s in CONTACT_SITES:
        _sub(contact, "pair", name=s, geom1="ground", geom2=s,
             **contact_pair_attributes(cfg, foot_invweight))
    return _to_text(root)


def _to_text(root: ET.Element) -> str:
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


def build_xml(cfg: Config) -> ModelXML:
    """The MJCF texts for ``cfg``.

    Two passes: the contact and limit stiffnesses of the 'mujoco' mode are scaled
    by MuJoCo's constant inverse weights (``body_invweight0`` of the feet,
    ``dof_invweight0`` of the hinges, computed at qpos = 0), which are known only
    once the body is compiled; they do not depend on those stiffnesses.
    """
    placeholder = {j: 1.0 for j in B.JOINTS}
    first = ModelXML(_body_xml(cfg, placeholder), _scene_xml(cfg, 1.0))
    m = compile_model(first)
    rnd = lambda w: float(f"{float(w):.{INVWEIGHT_DIGITS}g}")
    foot_w_mean = rnd(np.mean([m.body_invweight0[m.body(f).id, 0] for f in ("foot_r", "foot_l")]))
    hinge_w = {j: rnd(m.dof_invweight0[m.joint(j).dofadr[0]]) for j in B.JOINTS}
    return ModelXML(_body_xml(cfg, hinge_w), _scene_xml(cfg, foot_w_mean))


def compile_model(xml: ModelXML) -> mujoco.MjModel:
    """Compile the scene (with the body as its included asset) and check that the
    joint order is the one :class:`Coordinates` assumes."""
    m = mujoco.MjModel.from_xml_string(xml.scene, {BODY_FILE: xml.body.encode()})
    for k, name in enumerate(QPOS_JOINTS):
        j = m.joint(name)
        if j.qposadr[0] != k or j.dofadr[0] != k:
            raise RuntimeError(f"joint {name} compiled at qpos {j.qposadr[0]}, expected {k}: "
                               "coords.QPOS_JOINTS and the tree in mjcf._body_xml disagree")
    return m


def load_model(cfg: Config) -> mujoco.MjModel:
    """Compile the model (scene and body) for ``cfg``."""
    return compile_model(build_xml(cfg))


def write_models(cfg: Config, directory: str | Path) -> tuple[Path, Path]:
    """Write taga8.xml and scene.xml for ``cfg`` into ``directory`` (atomically)."""
    directory = Path(directory)
    xml = build_xml(cfg)
    paths = (directory / BODY_FILE, directory / SCENE_FILE)
    write_text(paths[0], xml.body)
    write_text(paths[1], xml.scene)
    return paths
