"""Enemy half-planes (5.11-5.17) against hand-computed geometry, speed polygon and accel box."""

import numpy as np
import pytest

from uav_mpc.constraints import EnemyConstraintBuilder, accel_box, speed_polygon, tangent_halfplane


def expect(h, normal, offset):
    np.testing.assert_allclose(h.normal, normal, atol=1e-12)
    assert h.offset == pytest.approx(offset, abs=1e-9)


def test_uav_due_south_gives_a_horizontal_tangent_line():
    # x_e == x_v: the thesis's slope m_e is infinite here; the line is y = 1500 - 250.
    h = tangent_halfplane(np.array([3000.0, 0.0]), np.array([3000.0, 1500.0]), 250.0)
    expect(h, [0, 1], 1250.0)  # y <= 1250


def test_uav_due_west_gives_a_vertical_tangent_line():
    # y_e == y_v: m_e = 0 and the thesis's perpendicular slope -1/m_e divides by zero.
    h = tangent_halfplane(np.array([0.0, 700.0]), np.array([1000.0, 700.0]), 400.0)
    expect(h, [1, 0], 600.0)  # x <= 600


def test_diagonal_geometry():
    uav, c, r = np.array([0.0, 0.0]), np.array([300.0, 400.0]), 100.0  # distance 500
    h = tangent_halfplane(uav, c, r)
    n = np.array([0.6, 0.8])
    expect(h, n, n @ c - r)  # 0.6 x + 0.8 y <= 400
    tangent_point = c - r * n
    assert h.normal @ tangent_point == pytest.approx(h.offset)
    assert h.contains(uav) and not h.contains(c)


def test_deflected_case_rotates_the_tangent_point_about_the_platform():
    uav, c, r = np.array([0.0, 0.0]), np.array([0.0, 1000.0]), 250.0
    h = tangent_halfplane(uav, c, r, np.deg2rad(30))
    # Nearest point (0, 750) rotated +30 deg about c: c + 250 (sin 30, -cos 30) (5.17).
    p = c + r * np.array([np.sin(np.pi / 6), -np.cos(np.pi / 6)])
    n_out = (p - c) / r
    expect(h, -n_out, -(n_out @ p))


def builder(deg=30.0):
    return EnemyConstraintBuilder(np.deg2rad(deg), np.deg2rad(22.5))


def test_deflection_triggers_only_when_heading_points_at_the_platform():
    c, r = np.array([0.0, 1500.0]), 250.0
    b = builder()
    head_on = b.build(np.zeros(2), np.array([0.0, 20.0]), "e", c, r)
    assert not np.allclose(head_on.normal, [0, 1])
    crossing = builder().build(np.zeros(2), np.array([20.0, 0.0]), "e", c, r)
    expect(crossing, [0, 1], 1250.0)


def test_deflection_side_is_chosen_once_and_kept():
    c, r = np.array([0.0, 1500.0]), 250.0
    b = builder()
    first = b.build(np.zeros(2), np.array([-1.0, 20.0]), "e", c, r)  # platform slightly right
    side = b.sides["e"]
    later = b.build(np.zeros(2), np.array([1.0, 20.0]), "e", c, r)  # now slightly left
    assert b.sides["e"] == side
    np.testing.assert_allclose(first.normal, later.normal)


def test_deflection_never_excludes_the_current_position():
    c, r = np.array([0.0, 300.0]), 250.0  # 50 m outside: a 45 deg rotation would cut the UAV off
    h = builder(45.0).build(np.zeros(2), np.array([0.0, 20.0]), "e", c, r)
    expect(h, [0, 1], 50.0)
    assert h.contains(np.zeros(2))


def test_speed_polygon_is_inscribed_in_the_speed_circle():
    a, b = speed_polygon(60.0, 16)
    ang = np.linspace(0, 2 * np.pi, 721)
    on_circle = 60.0 * np.column_stack([np.cos(ang), np.sin(ang)])
    vertices = np.array(
        [
            np.linalg.solve(np.vstack([a[i], a[(i + 1) % 16]]), [b[i], b[(i + 1) % 16]])
            for i in range(16)
        ]
    )
    np.testing.assert_allclose(np.hypot(*vertices.T), 60.0)  # every vertex on the circle
    assert np.all((on_circle @ a.T).max(axis=1) >= b.min() - 1e-9)  # the circle is not inside
    assert np.all(np.hypot(*a.T) == pytest.approx(1.0))


def test_accel_box_is_per_axis():
    a, b = accel_box(20.0)
    assert np.all(a @ [20.0, 20.0] <= b + 1e-12) and np.any(a @ [20.1, 0.0] > b)
