"""The ground of eq. 11: ramp, spring to the latched rest point, one-way damper."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from taga_mj.model.functions import f, ramp
from taga_mj.model.body.ground import (ContactLatch, Terrain, center_of_pressure, ground_forces,
                                       update_latches)
from taga_mj.config.packing import pack_group


def test_ramp_as_printed():
    x = np.array([-0.5, -1e-9, 0.0, 0.002, 0.005, 0.01, 0.0100001, 3.0])
    assert np.allclose(ramp(x), [0, 0, 0, 0.2, 0.5, 1.0, 1.0, 1.0])
    assert np.allclose(f(np.array([-2.0, 0.0, 3.0])), [0, 0, 3])


def _one_point(cfg, x, y, vx, vy, x_rest, engaged=True):
    pos = np.zeros((4, 2)); vel = np.zeros((4, 2))
    pos[:, 1] = 1.0  # the other points are far above the ground
    pos[0] = (x, y); vel[0] = (vx, vy)
    latch = ContactLatch(np.array([engaged, False, False, False]),
                         np.array([x_rest, 0, 0, 0], dtype=float))
    F = np.full((4, 2), np.nan)
    ground_forces(pos, vel, latch.engaged, latch.x_rest, pack_group(cfg.ground),
                  pack_group(cfg.extensions), F)
    return F[0]


def test_spring_pulls_to_the_latched_point(cfg):
    kg = cfg.ground.k_g
    F = _one_point(cfg, 0.503, -0.02, 0.0, 0.0, 0.5)
    assert F[0] == pytest.approx(-kg * 0.003)
    assert F[1] == pytest.approx(kg * 0.02)
    F = _one_point(cfg, 0.497, -0.02, 0.0, 0.0, 0.5)
    assert F[0] == pytest.approx(+kg * 0.003)


def test_vertical_damper_acts_only_in_compression(cfg):
    kg, bg = cfg.ground.k_g, cfg.ground.b_g
    down = _one_point(cfg, 0.5, -0.02, 0.0, -0.1, 0.5)
    up = _one_point(cfg, 0.5, -0.02, 0.0, +0.1, 0.5)
    assert down[1] == pytest.approx(kg * 0.02 + bg * 0.1)
    assert up[1] == pytest.approx(kg * 0.02)
    # the horizontal damper acts both ways
    assert _one_point(cfg, 0.5, -0.02, 0.2, 0, 0.5)[0] == pytest.approx(-bg * 0.2)
    assert _one_point(cfg, 0.5, -0.02, -0.2, 0, 0.5)[0] == pytest.approx(bg * 0.2)


def test_ramp_scales_both_components(cfg):
    kg, bg = cfg.ground.k_g, cfg.ground.b_g
    d = 0.004
    F = _one_point(cfg, 0.51, -d, 0.1, -0.2, 0.5)
    s = 100 * d
    assert F[1] == pytest.approx((kg * d + bg * 0.2) * s)  # = 100 k_g d^2 + ...
    assert F[0] == pytest.approx((-kg * 0.01 - bg * 0.1) * s)
    assert np.all(_one_point(cfg, 0.5, 0.001, 0, -1, 0.5) == 0)   # above ground: no force
    assert np.all(_one_point(cfg, 0.5, -0.02, 0, -1, 0.5, engaged=False) == 0)


def test_latch_at_touchdown_and_release_at_liftoff(cfg):
    g = pack_group(cfg.ground)
    latch = ContactLatch()
    pos = np.array([[0.3, 0.01], [0.4, -0.001], [0.5, 0.02], [0.6, 0.0]])
    update_latches(pos, latch.engaged, latch.x_rest, g)
    assert latch.engaged.tolist() == [False, True, False, False]
    assert latch.x_rest[1] == 0.4
    pos[1] = (0.45, -0.003)          # sliding while on the ground keeps the rest point
    update_latches(pos, latch.engaged, latch.x_rest, g)
    assert latch.x_rest[1] == 0.4
    pos[1] = (0.46, 0.001)           # lift-off releases it
    update_latches(pos, latch.engaged, latch.x_rest, g)
    assert not latch.engaged[1]
    pos[1] = (0.7, -0.0001)          # the next touchdown latches anew
    update_latches(pos, latch.engaged, latch.x_rest, g)
    assert latch.engaged[1] and latch.x_rest[1] == 0.7


def test_terrain_profiles(cfg):
    g = cfg.ground
    x = np.array([-1.0, 0.0, 1.0, 2.0])
    assert np.allclose(Terrain(g)(x), 0.0)
    slope = Terrain(dataclasses.replace(g, terrain="slope", slope=0.1, x0=0.0))
    assert np.allclose(slope(x), [0, 0, np.tan(0.1), 2 * np.tan(0.1)])
    step = Terrain(dataclasses.replace(g, terrain="step", amplitude=0.02, x0=1.0))
    assert np.allclose(step(x), [0, 0, 0.02, 0.02])
    sine = Terrain(dataclasses.replace(g, terrain="sine", amplitude=0.01, wavelength=4.0, x0=0.0))
    assert np.allclose(sine(x), [0, 0, 0.01, 0.0], atol=1e-12)


def test_random_bumps(cfg):
    """Bumps: flat before x0, continuous at x0, piecewise linear between bumps every
    wavelength, heights in [0, amplitude], the same for the same seed, others for others."""
    bumps = lambda seed: Terrain(dataclasses.replace(cfg.ground, terrain="bumps",  # noqa: E731
                                                     amplitude=0.02, wavelength=0.5, x0=2.0,
                                                     seed=seed))
    x = np.linspace(0.0, 30.0, 60001)
    y = bumps(3)(x)
    assert np.all(y[x <= 2.0] == 0.0)
    assert y.min() >= 0.0 and y.max() <= 0.02 and y.max() > 0.015
    assert np.max(np.abs(np.diff(y))) < 0.02 * (x[1] - x[0]) / 0.5 * 1.0001   # slopes <= a / w
    knots = 2.0 + 0.5 * np.arange(1, 50)
    mid = bumps(3)(knots[:-1] + 0.25)
    assert np.allclose(mid, 0.5 * (bumps(3)(knots[:-1]) + bumps(3)(knots[1:])))
    assert np.array_equal(y, bumps(3)(x)) and not np.array_equal(y, bumps(4)(x))
    assert not Terrain(dataclasses.replace(cfg.ground, terrain="bumps", amplitude=0.02)).is_flat


def test_ground_on_a_step_uses_the_height_at_the_rest_point(cfg):
    g = dataclasses.replace(cfg.ground, terrain="step", amplitude=0.05, x0=1.0)
    gp = pack_group(g)
    pos = np.zeros((4, 2)); pos[:, 1] = 1.0
    pos[0] = (1.2, 0.04)              # 1 cm into the raised step
    latch = ContactLatch()
    update_latches(pos, latch.engaged, latch.x_rest, gp)
    F = np.full((4, 2), np.nan)
    ground_forces(pos, np.zeros((4, 2)), latch.engaged, latch.x_rest, gp,
                  pack_group(cfg.extensions), F)
    assert F[0, 1] == pytest.approx(g.k_g * 0.01 * 1.0)


def test_cop(cfg):
    g = pack_group(cfg.ground)
    F = np.array([[0, 100.0], [0, 300.0], [0, 0.0], [0, 0.0]])
    assert center_of_pressure(F, np.array([0.0, 1.0, 5.0, 5.0]), g) == (0.75, 0.0)
    x, y = center_of_pressure(np.zeros((4, 2)), np.zeros(4), g)
    assert np.isnan(x) and np.isnan(y)


def _variant(cfg, **kw):
    import dataclasses
    return dataclasses.replace(cfg, ground=dataclasses.replace(cfg.ground, **kw))


def _one_point_force(cfg, pen, vy, vx=0.0, dx=0.0):
    pos = np.array([[dx, -pen], [0, 1], [0, 1], [0, 1]], float)
    vel = np.array([[vx, vy], [0, 0], [0, 0], [0, 0]], float)
    engaged = np.array([True, False, False, False])
    F = np.full((4, 2), np.nan)
    ground_forces(pos, vel, engaged, np.zeros(4), pack_group(cfg.ground),
                  pack_group(cfg.extensions), F)
    return F[0]


def test_eq11_variants_for_the_contact_diagnosis(cfg):
    """The diagnosis variants change one feature each; the printed eq. 11 is the default."""
    pen, s = 0.004, 0.4                       # inside the ramp: 1(p) = 0.4
    k, b = cfg.ground.k_g, cfg.ground.b_g
    assert cfg.ground.damping == "one-sided" and cfg.ground.tangential == "latched"
    # rising point (vy > 0): one-sided has no damping, two-sided pulls down, clamped at 0
    assert _one_point_force(cfg, pen, 0.01)[1] == pytest.approx(k * pen * s)
    two = _variant(cfg, damping="two-sided")
    assert _one_point_force(two, pen, 0.01)[1] == pytest.approx(k * pen * s - b * 0.01 * s)
    assert _one_point_force(two, pen, 1.0)[1] == 0.0
    # spring ramp squared
    sq = _variant(cfg, spring_ramp="square")
    assert _one_point_force(sq, pen, 0.0)[1] == pytest.approx(k * pen * s * s)
    # viscous tangential: no spring to the latched point, -b_t xdot
    vis = _variant(cfg, tangential="viscous")
    assert _one_point_force(vis, pen, 0.0, vx=0.1, dx=0.003)[0] == pytest.approx(
        -cfg.ground.b_t * 0.1 * s)
    assert _one_point_force(cfg, pen, 0.0, vx=0.1, dx=0.003)[0] == pytest.approx(
        (-k * 0.003 - b * 0.1) * s)
