"""Tests for stuntman.sim.geometry and stuntman.sim.sensors, with hand-computed expectations.

The state is written by hand (root orientation, velocities, time) and the sensors are read after
``mj_forward``; nothing here depends on a simulated trajectory.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from stuntman.sim.geometry import convex_hull, interval_signed_distance, signed_distance
from stuntman.sim.sensors import COM_ACC_FILTER_S, GRAVITY, SensorSuite
from stuntman.sim.world import CharacterConfig, World

KINDS = ("skeleton3d", "terminator2d")
LYING_HEIGHT_M = 0.15


def _pts(poly) -> np.ndarray:
    """A polygon (list of (x, y) or (k, 2) array) as a (k, 2) float array."""
    return np.asarray(poly, dtype=float).reshape(-1, 2)


def _signed_area(poly) -> float:
    poly = _pts(poly)
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _as_set(points) -> set:
    return {(round(float(p[0]), 9), round(float(p[1]), 9)) for p in points}


# --- geometry ---------------------------------------------------------------------------------------
def test_convex_hull_square_with_interior_and_edge_points():
    corners = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    extra = np.array([[0.5, 0.5], [0.2, 0.7], [0.5, 0.0], [1.0, 0.3], [0.0, 0.0]])  # interior, edge, duplicate
    rng = np.random.default_rng(0)
    pts = np.concatenate([corners, extra])[rng.permutation(len(corners) + len(extra))]
    hull = _pts(convex_hull(pts))
    assert hull.shape == (4, 2)
    assert _as_set(hull) == _as_set(corners)
    assert _signed_area(hull) == pytest.approx(1.0)  # positive area: counter-clockwise
    # consecutive edges turn left everywhere
    for i in range(4):
        a, b, c = hull[i], hull[(i + 1) % 4], hull[(i + 2) % 4]
        assert (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) > 0


def test_convex_hull_degenerate_inputs():
    assert len(convex_hull(np.zeros((0, 2)))) == 0
    np.testing.assert_array_equal(_pts(convex_hull(np.array([[2.0, 3.0], [2.0, 3.0]]))), [[2.0, 3.0]])
    seg = convex_hull(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [0.5, 0.5]]))  # collinear
    assert _as_set(seg) == {(0.0, 0.0), (2.0, 2.0)}


UNIT_SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


@pytest.mark.parametrize("p, expected", [
    ((0.5, 0.5), 0.5),      # centre
    ((0.1, 0.5), 0.1),      # near the left edge
    ((0.5, 0.95), 0.05),    # near the top edge
    ((1.2, 0.5), -0.2),     # 0.2 outside the right edge
    ((0.5, -0.2), -0.2),    # 0.2 below
    ((1.3, 1.4), -0.5),     # outside a corner: hypot(0.3, 0.4)
    ((1.0, 0.5), 0.0),      # on the boundary
])
def test_signed_distance_unit_square(p, expected):
    assert signed_distance(UNIT_SQUARE, np.array(p)) == pytest.approx(expected, abs=1e-12)


def test_signed_distance_degenerate_hulls():
    assert signed_distance(np.array([[0.0, 0.0]]), np.array([3.0, 4.0])) == pytest.approx(-5.0)
    assert signed_distance(np.array([[0.0, 0.0]]), np.array([0.0, 0.0])) == 0.0
    seg = np.array([[0.0, 0.0], [2.0, 0.0]])
    assert signed_distance(seg, np.array([1.0, 1.0])) == pytest.approx(-1.0)   # above the middle
    assert signed_distance(seg, np.array([3.0, 0.0])) == pytest.approx(-1.0)   # beyond an end
    assert signed_distance(seg, np.array([-3.0, 4.0])) == pytest.approx(-5.0)  # nearest the other end
    assert signed_distance(np.zeros((0, 2)), np.array([0.0, 0.0])) == -np.inf


@pytest.mark.parametrize("lo, hi, x, expected", [
    (0.0, 1.0, 0.25, 0.25), (0.0, 1.0, 0.5, 0.5), (0.0, 1.0, 1.5, -0.5), (0.0, 1.0, -0.1, -0.1),
    (-0.2, 0.3, 0.3, 0.0), (1.0, 1.0, 1.0, 0.0), (1.0, 1.0, 1.4, -0.4),
])
def test_interval_signed_distance(lo, hi, x, expected):
    assert interval_signed_distance(lo, hi, x) == pytest.approx(expected, abs=1e-12)


def test_interval_signed_distance_empty_interval():
    assert interval_signed_distance(np.inf, -np.inf, 0.0) == -np.inf


# --- a standing character -----------------------------------------------------------------------------
def _world(kind: str, **cfg):
    w = World([CharacterConfig(kind, **cfg)])
    w.reset()
    return w, SensorSuite(w), w.characters[0]


def _sense(w, suite):
    mujoco.mj_forward(w.model, w.data)
    return suite.update()[0]


def _foot_xy(w, ch):
    d = w.data
    return {w.model.geom(int(g)).name.split("/")[-1]: d.geom_xpos[g, :2].copy()
            for gs in ch.foot_geoms.values() for g in gs}


def _point_line_distance(p, a, b):
    """Distance from p to the line through a, b (positive on the left of a -> b)."""
    e = b - a
    return float((e[0] * (p[1] - a[1]) - e[1] * (p[0] - a[0])) / math.hypot(*e))


def test_support_polygon_of_standing_skeleton_by_hand():
    w, suite, ch = _world("skeleton3d")
    s = suite.update()[0]
    xy = _foot_xy(w, ch)
    assert len(xy) == 8
    # Feet parallel and level: the hull is the rectangle of the four lateral spheres; the medial ones
    # lie on its heel and toe edges (collinear, dropped). CCW: back-right, front-right, front-left, back-left.
    corners = [xy["foot_r_heel_lat"], xy["foot_r_toe_lat"], xy["foot_l_toe_lat"], xy["foot_l_heel_lat"]]
    assert _as_set(s.support) == _as_set(corners)
    assert _pts(s.support).shape == (4, 2)
    assert _signed_area(s.support) > 0
    for name in ("foot_l_heel_med", "foot_l_toe_med", "foot_r_heel_med", "foot_r_toe_med"):
        p = xy[name]
        assert min(_point_line_distance(p, corners[i], corners[(i + 1) % 4]) for i in range(4)) > -1e-9
    # margin: distance from the COM (subtree COM of the pelvis) to the nearest edge
    com = w.data.subtree_com[ch.root_body]
    np.testing.assert_allclose(s.com, com, atol=1e-12)
    margin = min(_point_line_distance(com[:2], corners[i], corners[(i + 1) % 4]) for i in range(4))
    assert margin > 0.05  # the COM is well inside (sanity of the hand computation)
    assert s.support_margin == pytest.approx(margin, abs=1e-9)
    # the nearest edge is the heel line: COM is 0.5 mm ahead of the origin, the heels 8.5 cm behind
    assert margin == pytest.approx(com[0] - xy["foot_l_heel_lat"][0], abs=1e-9)
    assert s.com_in_support


@pytest.mark.parametrize("kind", KINDS)
def test_standing_character_scalar_sensors(kind):
    w, suite, ch = _world(kind)
    s = suite.update()[0]
    d = w.data
    assert s.foot_contact == {"l": True, "r": True}
    assert s.feet_on_ground
    assert s.orientation == "upright"
    assert s.trunk_tilt == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(s.trunk_up, [0, 0, 1], atol=1e-9)
    np.testing.assert_allclose(s.trunk_fwd, [1, 0, 0], atol=1e-9)
    assert s.head_height == d.xipos[ch.head_body, 2]
    assert s.pelvis_height == d.xpos[ch.root_body, 2]
    assert s.head_height > 1.4  # head COM of a 1.74 m adult
    assert s.heading == 0.0
    np.testing.assert_allclose(s.ankle_mid, 0.5 * (d.xpos[ch.foot_bodies["l"]] + d.xpos[ch.foot_bodies["r"]]))
    np.testing.assert_array_equal(s.q, d.qpos[ch.hinge_qadr])
    assert s.com_in_support and s.support_margin > 0
    assert s.standing and s.at_rest and not s.lying
    assert not s.non_foot_contact
    feet = [ch.body_index["foot_l"], ch.body_index["foot_r"]]
    assert np.flatnonzero(s.body_contact).tolist() == sorted(feet)
    assert s.t == 0.0


def test_support_interval_of_planar_character():
    w, suite, ch = _world("terminator2d")
    s = suite.update()[0]
    xs = [p[0] for p in _foot_xy(w, ch).values()]
    lo, hi = min(xs), max(xs)
    assert s.support_interval == pytest.approx((lo, hi), abs=1e-12)
    np.testing.assert_allclose(_pts(s.support), [[lo, 0.0], [hi, 0.0]], atol=1e-12)
    assert s.support_margin == pytest.approx(min(s.com[0] - lo, hi - s.com[0]), abs=1e-12)
    assert hi - lo == pytest.approx(w.characters[0].info.height_m / 1.74 * (0.258 - 2 * 0.0115 * 1.74), rel=1e-9)


# --- orientation classification ---------------------------------------------------------------------
def _quat(axis, deg):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    h = math.radians(deg) / 2
    return [math.cos(h), *(math.sin(h) * a)]


@pytest.mark.parametrize("axis, deg, expected, tilt_deg", [
    ((0, 1, 0), -90, "supine", 90),    # chest (anterior x) rotated to +z
    ((0, 1, 0), 90, "prone", 90),      # chest to -z
    ((1, 0, 0), 90, "side", 90),       # chest stays horizontal
    ((1, 0, 0), -90, "side", 90),
    ((1, 0, 0), 180, "inverted", 180),
    ((0, 1, 0), 180, "inverted", 180),
    ((0, 1, 0), -30, "upright", 30),   # leaning back 30 deg is still upright
    ((0, 0, 1), 70, "upright", 0),     # yaw changes nothing
])
def test_orientation_skeleton3d(axis, deg, expected, tilt_deg):
    w, suite, ch = _world("skeleton3d")
    d = w.data
    r = ch.root_qslice.start
    d.qpos[r:r + 3] = [0.0, 0.0, LYING_HEIGHT_M]
    d.qpos[r + 3:r + 7] = _quat(axis, deg)
    s = _sense(w, suite)
    assert s.orientation == expected
    assert math.degrees(s.trunk_tilt) == pytest.approx(tilt_deg, abs=1e-6)
    assert s.pelvis_height == pytest.approx(LYING_HEIGHT_M)
    if expected != "upright":
        assert not s.standing


@pytest.mark.parametrize("pitch_deg, expected", [
    (-90, "supine"), (90, "prone"), (180, "inverted"), (-180, "inverted"), (20, "upright"), (-40, "upright"),
    (-50, "supine"), (60, "prone"),
])
def test_orientation_terminator2d(pitch_deg, expected):
    w, suite, ch = _world("terminator2d")
    d = w.data
    r = ch.root_qslice.start
    d.qpos[r:r + 3] = [0.0, LYING_HEIGHT_M, math.radians(pitch_deg)]
    s = _sense(w, suite)
    assert s.orientation == expected
    tilt = min(abs(pitch_deg), 360 - abs(pitch_deg))
    assert math.degrees(s.trunk_tilt) == pytest.approx(tilt, abs=1e-6)


# --- COM velocity and acceleration --------------------------------------------------------------------
@pytest.mark.parametrize("kind", KINDS)
def test_com_velocity_of_translating_body(kind):
    w, suite, ch = _world(kind)
    d = w.data
    d.qvel[:] = 0.0
    d.qvel[ch.root_dslice.start] = 0.5  # root x (free joint: world-frame linear velocity; planar: slide x)
    s = _sense(w, suite)
    np.testing.assert_allclose(s.com_vel, [0.5, 0.0, 0.0], atol=1e-12)
    assert s.com_speed == pytest.approx(0.5)
    assert not s.standing  # 0.5 m/s is above the standing speed limit
    assert s.at_rest is False


def test_com_acceleration_first_order_filter():
    w, suite, ch = _world("skeleton3d")
    d = w.data
    x = ch.root_dslice.start
    times = [0.0, 0.01, 0.03, 0.04]
    vels = [0.0, 0.1, 0.1, 0.04]
    expected_acc = 0.0
    prev_t = prev_v = None
    for t, v in zip(times, vels):
        d.time = t
        d.qvel[:] = 0.0
        d.qvel[x] = v
        s = _sense(w, suite)
        if prev_t is not None:
            dt = t - prev_t
            alpha = dt / (COM_ACC_FILTER_S + dt)
            expected_acc = expected_acc + alpha * ((v - prev_v) / dt - expected_acc)
        assert s.com_acc[0] == pytest.approx(expected_acc, rel=1e-9, abs=1e-12)
        assert s.com_acc[1] == pytest.approx(0.0, abs=1e-12) and s.com_acc[2] == pytest.approx(0.0, abs=1e-12)
        prev_t, prev_v = t, v
    # by hand, the second update: raw 10 m/s^2 through alpha = 0.01 / 0.06
    w2, suite2, ch2 = _world("skeleton3d")
    suite2.update()
    w2.data.time = 0.01
    w2.data.qvel[ch2.root_dslice.start] = 0.1
    s2 = _sense(w2, suite2)
    assert s2.com_acc[0] == pytest.approx(10.0 * 0.01 / 0.06, rel=1e-9)
    assert s2.com_acc_norm == pytest.approx(10.0 / 6.0, rel=1e-9)


def test_repeated_update_at_same_time_keeps_com_acc():
    w, suite, ch = _world("skeleton3d")
    d = w.data
    suite.update()
    d.time = 0.01
    d.qvel[ch.root_dslice.start] = 0.1
    acc = _sense(w, suite).com_acc.copy()
    assert acc[0] > 1.0
    again = suite.update()[0]  # same tick, same state: a read must not change the value
    np.testing.assert_allclose(again.com_acc, acc)


# --- posture and capture point ----------------------------------------------------------------------
@pytest.mark.parametrize("kind", KINDS)
def test_posture_deviation(kind):
    w, suite, ch = _world(kind)
    joints = ("hip_flexion", "knee_flexion", "waist_flexion")
    s = suite.update()[0]
    assert len(s.joint_indices(joints)) == 5  # two hips, two knees, one waist
    assert s.posture_deviation("stand", joints) == pytest.approx(0.0, abs=1e-12)
    for side in ("l", "r"):
        i = ch.info.hinges.index(f"knee_flexion_{side}")
        w.data.qpos[ch.hinge_qadr[i]] += 0.1
    s = _sense(w, suite)  # the per-tick cache must be refreshed
    assert s.posture_deviation("stand", joints) == pytest.approx(0.2 / 5, abs=1e-12)
    assert s.posture_deviation("stand", ("knee_flexion",)) == pytest.approx(0.1, abs=1e-12)
    assert s.posture_deviation("stand", ("hip_flexion",)) == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(KeyError):
        s.posture_deviation("stand", ("tail_wag",))


def test_capture_margin_with_forward_velocity():
    w, suite, ch = _world("skeleton3d")
    d = w.data
    v = 0.3
    d.qvel[ch.root_dslice.start] = v
    s = _sense(w, suite)
    assert s.capture_margin < s.support_margin
    # by hand: capture point com + v / omega0 against the rectangle's toe edge
    xy = _foot_xy(w, ch)
    omega = math.sqrt(GRAVITY / s.com[2])
    cp_x = s.com[0] + v / omega
    toe, heel = xy["foot_l_toe_lat"][0], xy["foot_l_heel_lat"][0]
    y_l, y_r = xy["foot_l_heel_lat"][1], xy["foot_r_heel_lat"][1]
    expected = min(toe - cp_x, cp_x - heel, y_l - s.com[1], s.com[1] - y_r)
    assert s.capture_margin == pytest.approx(expected, abs=1e-9)
    assert s.capture_margin == pytest.approx(toe - cp_x, abs=1e-9)
    # backwards: the capture point approaches the heels
    d.qvel[ch.root_dslice.start] = -v
    s = _sense(w, suite)
    assert s.capture_margin == pytest.approx(s.com[0] - v / omega - heel, abs=1e-9)


def test_capture_margin_planar():
    w, suite, ch = _world("terminator2d")
    w.data.qvel[ch.root_dslice.start] = 0.3
    s = _sense(w, suite)
    lo, hi = s.support_interval
    cp = s.com[0] + 0.3 / math.sqrt(GRAVITY / s.com[2])
    assert s.capture_margin == pytest.approx(min(cp - lo, hi - cp), abs=1e-12)
    assert s.capture_margin < s.support_margin


# --- airborne: no support ----------------------------------------------------------------------------
@pytest.mark.parametrize("kind", KINDS)
def test_airborne_character_has_no_support(kind):
    w, suite, ch = _world(kind)
    z = ch.root_qslice.start + (1 if ch.info.planar else 2)
    w.data.qpos[z] += 0.5
    s = _sense(w, suite)
    assert w.data.ncon == 0
    assert s.foot_contact == {"l": False, "r": False}
    assert s.support_margin == -np.inf and not s.com_in_support
    assert not s.standing and not s.body_contact.any()


def test_sensor_arrays_are_read_only():
    w, suite, _ = _world("terminator2d")
    s = suite.update()[0]
    for name in ("q", "qd", "com", "com_vel", "com_acc"):
        with pytest.raises(ValueError):
            getattr(s, name)[0] = 1.0


def test_flat_data_view_reads_the_live_mjdata_arrays_and_cannot_write():
    """sim.databuf.DataView: one read-only float64 view over several MjData arrays; its positions give the
    arrays' current values after a step (a view, not a copy), and it keeps the MjData alive."""
    import gc

    from stuntman.sim.databuf import DataView

    w = World([CharacterConfig("skeleton3d", "c0")])
    w.reset(np.random.default_rng(0))
    d = w.data
    view = DataView(d, ("qpos", "qvel", "xpos", "actuator_force"))
    idx = view.index("qvel", range(d.qvel.size)) + view.index("xpos", range(d.xpos.size))
    flat = view.flat
    mujoco.mj_step(w.model, d, 3)
    np.testing.assert_array_equal(flat[idx], np.concatenate([d.qvel, d.xpos.ravel()]))
    with pytest.raises(ValueError):
        flat[0] = 1.0
    q = d.qpos.copy()
    del view, d, w
    gc.collect()
    np.testing.assert_array_equal(flat[:len(q)], q)  # the buffer is still there
