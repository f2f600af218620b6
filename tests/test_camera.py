"""Camera: projection of known points, rays through pixel centres, matrices."""

import math

import numpy as np
import pytest

import amrstitch


def test_look_at_projects_known_points():
    W, H, fov = 64, 48, 50.0
    cam = amrstitch.Camera.look_at((1, 2, 10), (1, 2, 0), (0, 1, 0), fov, W, H)
    half = math.tan(math.radians(fov) / 2) * 10  # half height of the view at distance 10
    pts = np.array(
        [
            [1, 2, 0],  # centre
            [1, 2 + half, 0],  # top edge
            [1, 2 - half, 0],  # bottom edge
            [1 + half * W / H, 2, 0],  # right edge
            [1 + half / 2, 2 + half / 2, 0],
        ]
    )
    px = cam.project(pts)
    x5 = W / 2 * (1 + 0.5 * H / W)  # half/2 of a half-width of half*W/H
    expect = [[W / 2, H / 2], [W / 2, 0], [W / 2, H], [W, H / 2], [x5, H / 4]]
    np.testing.assert_allclose(px, expect, atol=1e-9)
    # Points behind the camera are NaN.
    assert np.isnan(cam.project(np.array([[1, 2, 11]]))).all()


def test_orthographic_projects_known_points():
    W, H = 40, 20
    cam = amrstitch.Camera.orthographic((0, -10, 0), (0, 0, 0), (0, 0, 1), 4.0, W, H)
    # Looking along +y with z up: right is +x. Height 4 -> width 8.
    pts = np.array([[0, 3, 0], [4, 7, 2], [-4, 0, -2], [1, 100, 1]])
    np.testing.assert_allclose(cam.project(pts), [[20, 10], [40, 0], [0, 20], [25, 5]], atol=1e-9)
    assert cam.is_orthographic


@pytest.mark.parametrize("ortho", [False, True])
def test_rays_pass_through_pixel_centres(ortho):
    W, H = 17, 11
    args = ((3, -4, 5), (0.5, 0.25, 0), (0, 0, 1))
    cam = (
        amrstitch.Camera.orthographic(*args, 3.0, W, H)
        if ortho
        else amrstitch.Camera.look_at(*args, 40.0, W, H)
    )
    for px, py in [(0, 0), (16, 10), (8, 5), (3, 9)]:
        o, d, tmin, tmax = cam.ray(px, py)
        assert abs(np.linalg.norm(d) - 1) < 1e-14
        p = np.asarray(o) + 7.5 * np.asarray(d)
        np.testing.assert_allclose(cam.project(p)[0], [px + 0.5, py + 0.5], atol=1e-9)
        assert tmin == 0 and math.isinf(tmax)


@pytest.mark.parametrize("ortho", [False, True])
def test_from_matrices_equals_look_at(ortho):
    W, H = 32, 24
    args = ((2, 3, -6), (0, 0.5, 1), (0, 1, 0))
    cam = (
        amrstitch.Camera.orthographic(*args, 2.5, W, H)
        if ortho
        else amrstitch.Camera.look_at(*args, 35.0, W, H)
    )
    same = amrstitch.Camera.from_matrices(cam.world_to_camera, cam.projection, W, H)
    assert same.is_orthographic == ortho
    pts = np.random.default_rng(0).uniform(-1, 2, (50, 3))
    np.testing.assert_allclose(same.project(pts), cam.project(pts), atol=1e-9)
    for px, py in [(0, 0), (31, 23), (10, 7)]:
        a, b = cam.ray(px, py), same.ray(px, py)
        np.testing.assert_allclose(a[1], b[1], atol=1e-12)
        # The same line: origins differ only along the direction.
        diff = np.asarray(b[0]) - np.asarray(a[0])
        np.testing.assert_allclose(np.cross(diff, a[1]), 0, atol=1e-12)


def blender_like_projection(near, far, shift_x=0.0, ortho_scale=None, aspect=1.5, lens_h=1.0):
    """OpenGL projection as Blender builds it (frustum with shift / ortho box)."""
    if ortho_scale is None:
        r, t = lens_h * aspect, lens_h
        sx = 2 * shift_x * r
        left, right, bottom, top = (-r + sx) * near, (r + sx) * near, -t * near, t * near
        return np.array(
            [
                [2 * near / (right - left), 0, (right + left) / (right - left), 0],
                [0, 2 * near / (top - bottom), (top + bottom) / (top - bottom), 0],
                [0, 0, -(far + near) / (far - near), -2 * far * near / (far - near)],
                [0, 0, -1, 0],
            ]
        )
    half_w, half_h = ortho_scale / 2, ortho_scale / 2 / aspect
    return np.array(
        [
            [1 / half_w, 0, 0, -2 * shift_x],
            [0, 1 / half_h, 0, 0],
            [0, 0, -2 / (far - near), -(far + near) / (far - near)],
            [0, 0, 0, 1],
        ]
    )


def test_from_matrices_clips_and_shifts():
    W, H = 30, 20
    w2c = np.eye(4)
    w2c[2, 3] = -10.0  # camera at z = 10 looking down -z
    proj = blender_like_projection(near=2.0, far=15.0)
    cam = amrstitch.Camera.from_matrices(w2c, proj, W, H)
    assert cam.near == pytest.approx(2.0) and cam.far == pytest.approx(15.0)
    o, d, tmin, tmax = cam.ray(15, 10)
    # Near the centre pixel: t is world distance from the eye, clipped to [2, 15] along -z.
    assert tmin == pytest.approx(2.0 / -d[2]) and tmax == pytest.approx(15.0 / -d[2])
    shifted = amrstitch.Camera.from_matrices(w2c, blender_like_projection(2.0, 15.0, 0.1), W, H)
    p = np.array([[0.0, 0.0, 0.0]])
    # Blender's shift x of 0.1 moves the image by 0.1 of its width.
    assert shifted.project(p)[0, 0] - cam.project(p)[0, 0] == pytest.approx(-0.1 * W)
    ortho = amrstitch.Camera.from_matrices(w2c, blender_like_projection(1.0, 20.0, 0, 6.0), W, H)
    np.testing.assert_allclose(ortho.project(np.array([[3.0, 2.0, 0.0]])), [[W, 0]], atol=1e-9)
    o, d, tmin, tmax = ortho.ray(0, 0)
    np.testing.assert_allclose(d, [0, 0, -1], atol=1e-15)
    assert tmin == pytest.approx(1.0) and tmax == pytest.approx(20.0)


def test_bad_cameras_raise():
    with pytest.raises(ValueError):
        amrstitch.Camera.look_at((0, 0, 0), (0, 0, 0), (0, 1, 0), 40, 8, 8)
    with pytest.raises(ValueError):
        amrstitch.Camera.look_at((0, 0, 1), (0, 0, 0), (0, 0, 1), 40, 8, 8)
    with pytest.raises(ValueError):
        amrstitch.Camera.look_at((0, 0, 1), (0, 0, 0), (0, 1, 0), 0, 8, 8)
    with pytest.raises(ValueError):
        amrstitch.Camera.from_matrices(np.zeros((4, 4)), np.eye(4), 8, 8)


@pytest.mark.parametrize(
    "args, message",
    [
        (((0, 0, 0), (np.inf, 0, 0), (0, 0, 1)), "target must be finite"),
        (((0, 0, 0), (1, 0, 0), (np.nan, 0, 1)), "up must be finite"),
        (((np.nan, 0, 0), (1, 0, 0), (0, 0, 1)), "eye must be finite"),
        (((0, 0, 0), (0, 0, 0), (0, 0, 1)), "target equals eye"),
        (((0, 0, 0), (1, 0, 0), (2, 0, 0)), "up is parallel to the view direction"),
        (((0, 0, 0), (1, 0, 0), (0, 0, 0)), "up is zero"),
        (((-1.7e308, 0, 0), (1.7e308, 0, 0), (0, 0, 1)), "differences must not overflow"),
    ],
)
def test_camera_messages_say_what_is_wrong(args, message):
    with pytest.raises(ValueError, match=message):
        amrstitch.Camera.look_at(*args, 40, 8, 8)


@pytest.mark.parametrize("scale", [1e155, 1e200, 1e-200])
def test_look_at_with_huge_or_tiny_coordinates(scale):
    # |v|^2 used to overflow beyond 1e154 ("target equals eye"); normalising by the
    # largest component first keeps such cameras valid.
    cam = amrstitch.Camera.look_at((0, 0, 3 * scale), (0, 0, 2 * scale), (0, 1, 0), 40, 9, 9)
    o, d, tmin, tmax = cam.ray(4, 4)
    np.testing.assert_allclose(d, [0, 0, -1], atol=1e-15)
    assert o[2] == 3 * scale


def test_non_finite_projection_matrix_says_so():
    proj = np.eye(4)
    proj[2, 2] = np.nan
    with pytest.raises(ValueError, match="projection has non-finite entries"):
        amrstitch.Camera.from_matrices(np.eye(4), proj, 8, 8)
    with pytest.raises(ValueError, match="world_to_camera has non-finite entries"):
        w = np.eye(4)
        w[0, 3] = np.inf
        amrstitch.Camera.from_matrices(w, np.eye(4), 8, 8)
