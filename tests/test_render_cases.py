"""Shared builders for the render tests (no tests here)."""

from __future__ import annotations

import numpy as np

import amrstitch


def two_level(rng=None, value=None, ratio=2, origin=(0.0, 0.0, 0.0), dx0=1.0):
    """8^3 coarse box with two touching fine boxes inside (proper nesting)."""
    rng = rng or np.random.default_rng(1)

    def data(shape):
        return np.full(shape, value, float) if value is not None else rng.random(shape)

    r = ratio
    boxes = [
        (0, (0, 0, 0), (7, 7, 7), data((8, 8, 8))),
        (1, (2 * r, 2 * r, 2 * r), (4 * r - 1, 5 * r - 1, 5 * r - 1), data((2 * r, 3 * r, 3 * r))),
        (1, (4 * r, 2 * r, 3 * r), (6 * r - 1, 4 * r - 1, 5 * r - 1), data((2 * r, 2 * r, 2 * r))),
    ]
    return amrstitch.Hierarchy.from_arrays(origin, dx0, [ratio], boxes)


def three_level(rng=None, value=None):
    rng = rng or np.random.default_rng(2)

    def data(shape):
        return np.full(shape, value, float) if value is not None else rng.random(shape)

    boxes = [
        (0, (0, 0, 0), (11, 11, 11), data((12, 12, 12))),
        (1, (6, 6, 6), (15, 15, 15), data((10, 10, 10))),
        (1, (4, 6, 16), (9, 11, 19), data((6, 6, 4))),
        (2, (16, 16, 16), (25, 25, 25), data((10, 10, 10))),
    ]
    return amrstitch.Hierarchy.from_arrays((0, 0, 0), 1.0, [2, 2], boxes)


def nested(levels, value=None, rng=None):
    """`levels` levels of 8^3 boxes, each nested in the centre of the one below."""
    rng = rng or np.random.default_rng(3)
    boxes, a = [], 0
    for level in range(levels):
        d = np.full((8, 8, 8), value, float) if value is not None else rng.random((8, 8, 8))
        boxes.append((level, (a, a, a), (a + 7, a + 7, a + 7), d))
        a = 2 * a + 4
    return amrstitch.Hierarchy.from_arrays((0, 0, 0), 1.0, [2] * (levels - 1), boxes)


def constant_tf(alpha=0.5, colour=(1.0, 0.5, 0.25)):
    rgba = np.array([[*colour, alpha], [*colour, alpha]])
    return amrstitch.TransferFunction(rgba, 0.0, 2.0)


def ramp_tf(vmin=0.0, vmax=1.0, scale="linear"):
    rgba = np.array([[1.0, 0.1, 0.0, 0.05], [0.2, 1.0, 0.1, 0.3], [0.0, 0.2, 1.0, 0.6]])
    return amrstitch.TransferFunction(rgba, vmin, vmax, scale=scale)


def chord_lengths(camera, lo, hi):
    """Length of each pixel's ray inside the box [lo, hi] (within the ray's t-range)."""
    out = np.zeros((camera.height, camera.width))
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    for y in range(camera.height):
        for x in range(camera.width):
            o, d, tmin, tmax = camera.ray(x, y)
            o, d = np.asarray(o), np.asarray(d)
            par = d == 0
            if np.any(par & ((o < lo) | (o >= hi))):
                continue  # parallel to a face plane and outside (half-open, as the renderer)
            with np.errstate(divide="ignore", invalid="ignore"):
                t1 = np.where(par, -np.inf, (lo - o) / np.where(par, 1, d))
                t2 = np.where(par, np.inf, (hi - o) / np.where(par, 1, d))
            a = max(np.max(np.minimum(t1, t2)), tmin)
            b = min(np.min(np.maximum(t1, t2)), tmax)
            out[y, x] = max(0.0, b - a)
    return out


def dual_box(h):
    """The level-0 dual box: between the outermost level-0 cell centres."""
    lo, hi = (np.array(v) for v in h.domain(0))
    dx, org = np.array(h.dx(0)), np.array(h.origin)
    return org + (lo + 0.5) * dx, org + (hi + 0.5) * dx


def final(mesh, camera, tf, **kw):
    return amrstitch.render_image(mesh, camera, tf, **kw)
