"""amrstitch.overlay: box lines land where the camera projects them and are dimmed by
the volume in front of them (no Blender)."""

import numpy as np
import pytest

import amrstitch
from amrstitch import defaults, overlay
from amrstitch.colormaps import LEVEL_COLOURS


def _scene(alpha: float):
    n = 8
    h = amrstitch.Hierarchy.from_arrays((0, 0, 0), 0.25, [], [(0, (0, 0, 0), (n - 1,) * 3,
                                                               np.ones((n, n, n)))])  # fmt: skip
    lo, hi = np.zeros(3), np.full(3, 2.0)
    corners = defaults.box_corners(lo, hi)
    target = (lo + hi) / 2
    right, up, forward = defaults.look_axes((1.0, -1.3, 0.8))
    ty = np.tan(np.radians(20))
    d = defaults.fit_distance(corners, target, right, up, forward, (-ty * 1.5, ty * 1.5),
                              (-ty, ty), 0.2)  # fmt: skip
    eye = target - forward * d
    cam = amrstitch.Camera.look_at(list(eye), list(target), (0, 0, 1), 40.0, 120, 80)
    rgba = np.array([[0.1, 0.1, 0.1, alpha], [0.1, 0.1, 0.1, alpha]])
    tf = amrstitch.TransferFunction(rgba, 0.0, 2.0)
    return h, cam, tf, corners, eye


@pytest.mark.parametrize("alpha", [0.0, 0.9999])
def test_lines_hidden_behind_the_volume_are_dimmed(alpha):
    h, cam, tf, corners, eye = _scene(alpha)
    mesh = amrstitch.Mesh(h)
    full = amrstitch.render_image(mesh, cam, tf).image
    edges = [(0, overlay.box_edges(h, 0))]
    layer, depth = overlay.line_layer(full.shape[:2], cam, edges, 1.0, 1.0)
    front = amrstitch.render_image(mesh, cam, tf, depth=depth).image
    out = overlay.composite_at_depth(full, front, layer)
    colour = np.array(LEVEL_COLOURS[0][:3])
    dist = np.linalg.norm(corners - eye, axis=1)
    near, far = corners[np.argmin(dist)], corners[np.argmax(dist)]
    for corner, hidden in ((near, False), (far, alpha > 0.5)):
        x, y = cam.project(corner[None])[0]
        px = out[int(y), int(x)]
        assert layer[int(y), int(x), 3] == 1.0  # the corner lands on a line pixel
        if hidden:
            assert np.abs(px[:3] - colour).max() > 0.2  # the volume hides it
            assert px[:3] == pytest.approx(full[int(y), int(x), :3], abs=0.01)
        else:
            assert px[:3] == pytest.approx(colour, abs=1e-3)
    # Pixels without lines are the volume as rendered.
    none = layer[..., 3] == 0
    np.testing.assert_allclose(out[none], full[none], atol=1e-6)
    # Drawn over (not depth-correct), the far corner shows whatever is in front.
    over = overlay.draw_boxes(full, cam, edges, 1.0, 1.0)
    x, y = cam.project(far[None])[0]
    assert over[int(y), int(x), :3] == pytest.approx(colour, abs=1e-6)
