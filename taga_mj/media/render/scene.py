"""The 3D scene (:mod:`taga_mj.media.render`, "Overlays" and the terrain): the body's
model and pose map (:func:`scene_parts`, shared with the live viewer), the ground-force
arrows and the terrain's profile as decorations of a ``mujoco.MjvScene``."""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import mujoco
import numpy as np

from ...config.params import Config
from ...model.body import mjcf
from ...model.body import segments as B
from ...model.body.coords import Coordinates
from ...model.body.ground import Terrain


#: Arrow length per body weight of ground force [m].
ARROW_M_PER_BODY_WEIGHT = 0.5
#: Arrows are drawn for forces above this fraction of body weight.
ARROW_MIN_FRACTION = 0.01
ARROW_WIDTH = 0.03
#: Arrows are drawn in the plane y = ARROW_Y, in front of both legs as the side
#: camera (at -y) sees them, so that neither leg hides them; the camera is 3.5 m
#: away, so the shift moves them on screen by a few percent of their distance from
#: the image centre.
ARROW_Y = -0.2
#: Arrow colours (RGBA) of the right and left foot: the legs' colours, lighter.
ARROW_RGBA = {B.FOOT_R: (1.0, 0.55, 0.45, 1.0), B.FOOT_L: (0.45, 0.7, 1.0, 1.0)}
#: Terrain tiles: length along x, the two alternating colours (scene.xml's floor
#: checker), extent across (y of the front face, just in front of the arrows so
#: that the side camera sees the profile edge; y of the back), drawn half-width in
#: x around the camera, and the segment length used on a sine profile. The
#: profile's front edge is traced by a thin line of colour EDGE_RGBA.
TILE_M = 0.5
TILE_RGBA = ((0.2, 0.3, 0.4, 1.0), (0.3, 0.4, 0.5, 1.0))
TERRAIN_Y = (-0.35, 4.0)
EDGE_RGBA = (0.85, 0.9, 0.95, 1.0)
EDGE_WIDTH = 0.006
TERRAIN_HALF_SPAN_M = 8.0
SINE_SEGMENTS_PER_WAVELENGTH = 16
#: The fine grid of a sine is used within this distance of the camera, where the
#: profile's front edge is in view; further out the tiles' edges suffice.
FINE_HALF_SPAN_M = 4.0


def _new_geom(scene) -> Any:
    if scene.ngeom >= scene.maxgeom:
        raise RuntimeError(f"scene is full ({scene.maxgeom} geoms); raise max_geom")
    g = scene.geoms[scene.ngeom]
    scene.ngeom += 1
    return g


def add_force_arrows(scene, points: np.ndarray, F: np.ndarray, body_weight: float) -> int:
    """Append an arrow per heel and toe to ``scene`` (a ``mujoco.MjvScene``), from the
    contact point (``points`` (4, 3), world; drawn at y = :data:`ARROW_Y`) along its ground force (``F`` (4, 2),
    (F_x, F_y) of eq. 11, F_y along world z); returns how many were drawn."""
    scale = ARROW_M_PER_BODY_WEIGHT / body_weight
    n = 0
    for k in range(len(B.CONTACTS)):
        fx, fy = F[k]
        if math.hypot(fx, fy) < ARROW_MIN_FRACTION * body_weight:
            continue
        p = np.array(points[k], dtype=float)
        p[1] = ARROW_Y
        g = _new_geom(scene)
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3),
                            np.eye(3).ravel(),
                            np.array(ARROW_RGBA[B.CONTACT_FOOT[k]], dtype=np.float32))
        mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_ARROW, ARROW_WIDTH, p,
                             p + scale * np.array([fx, 0.0, fy]))
        g.category = mujoco.mjtCatBit.mjCAT_DECOR
        n += 1
    return n


def terrain_pieces(terrain: Terrain, x_lo: float, x_hi: float,
                   fine: tuple[float, float] | None = None) -> np.ndarray:
    """Breakpoints (m,) in x at which the drawn profile changes: tile edges, the
    terrain's onset x0, and on a sine a grid of :data:`SINE_SEGMENTS_PER_WAVELENGTH`
    per wavelength over ``fine`` (default: all of [x_lo, x_hi])."""
    xs = [x_lo, x_hi]
    xs += list(np.arange(math.ceil(x_lo / TILE_M), math.floor(x_hi / TILE_M) + 1) * TILE_M)
    if x_lo < terrain.x0 < x_hi:
        xs.append(terrain.x0)
    if terrain.kind == "sine":
        f_lo, f_hi = fine if fine is not None else (x_lo, x_hi)
        dx = terrain.wavelength / SINE_SEGMENTS_PER_WAVELENGTH
        start = max(f_lo, x_lo, terrain.x0)
        stop = min(f_hi, x_hi)
        if start < stop:
            xs += list(np.arange(start, stop, dx))
    xs = np.unique(np.asarray(xs, dtype=float))
    return xs[(xs >= x_lo) & (xs <= x_hi)]


def add_terrain(scene, terrain: Terrain, x_center: float,
                half_span: float = TERRAIN_HALF_SPAN_M) -> int:
    """Append the profile y_g(x) for |x - x_center| <= half_span as boxes whose top
    faces follow it (each box spans one piece of :func:`terrain_pieces` and reaches
    below the lowest point drawn), and a line along their front top edge; returns
    the number of pieces drawn."""
    xs = terrain_pieces(terrain, x_center - half_span, x_center + half_span,
                        fine=(x_center - FINE_HALF_SPAN_M, x_center + FINE_HALF_SPAN_M))
    # a step is vertical at x0: evaluate each piece just inside its ends
    eps = 1e-9
    xa, xb = xs[:-1], xs[1:]
    ya, yb = terrain(xa + eps), terrain(xb - eps)
    depth = float(max(ya.max(), yb.max()) - min(ya.min(), yb.min())) + 0.5
    y_front, y_back = TERRAIN_Y
    edge_rgba = np.array(EDGE_RGBA, dtype=np.float32)
    yc, yh = 0.5 * (y_front + y_back), 0.5 * (y_back - y_front)
    for i in range(len(xa)):
        dx, dz = xb[i] - xa[i], yb[i] - ya[i]
        L = math.hypot(dx, dz)
        ux, uz = dx / L, dz / L                     # along the top; normal (-uz, ux)
        cx = 0.5 * (xa[i] + xb[i]) + uz * depth / 2
        cz = 0.5 * (ya[i] + yb[i]) - ux * depth / 2
        tile = int(math.floor(0.5 * (xa[i] + xb[i]) / TILE_M)) % 2
        g = _new_geom(scene)
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_BOX,
                            np.array([L / 2, yh, depth / 2]), np.array([cx, yc, cz]),
                            np.array([ux, 0.0, -uz, 0.0, 1.0, 0.0, uz, 0.0, ux]),
                            np.array(TILE_RGBA[tile], dtype=np.float32))
        g.category = mujoco.mjtCatBit.mjCAT_DECOR
        e = _new_geom(scene)
        mujoco.mjv_initGeom(e, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3),
                            np.eye(3).ravel(), edge_rgba)
        mujoco.mjv_connector(e, mujoco.mjtGeom.mjGEOM_CAPSULE, EDGE_WIDTH,
                             np.array([xa[i], y_front, ya[i]]), np.array([xb[i], y_front, yb[i]]))
        e.category = mujoco.mjtCatBit.mjCAT_DECOR
    return len(xa)


class SceneParts(NamedTuple):
    """What drawing the body needs, shared by the video and the live viewer:
    the compiled model of ``cfg`` and its data, the qpos map, the terrain, the
    body weight (for force arrows), the heel/toe geoms and the floor's geom group."""

    model: Any
    data: Any
    coords: Any
    terrain: Terrain
    body_weight: float
    contact_geoms: list[int]
    floor_group: int


def scene_parts(cfg: Config) -> SceneParts:
    model = mjcf.load_model(cfg)
    geom = B.Geometry.from_params(cfg.body)
    return SceneParts(model, mujoco.MjData(model), Coordinates(cfg.body), Terrain(cfg.ground),
                      geom.total_mass * cfg.body.g,
                      [model.geom(s).id for s in mjcf.CONTACT_SITES],
                      int(model.geom_group[model.geom("floor").id]))
