"""Exact faces: the renderer meets stitch and border cells at the bilinear patches of the
trilinear interpolant (Mesh.sample's cells), so a linear field, which the mesh reproduces
exactly, renders to its analytic integral, and a ray's length inside the rendered volume
is its length inside the mesh, also where fine boxes reach past the coarse dual box.

The truth here is independent of the renderer's geometry: where a ray is inside the mesh
(and outside "no data" cells) comes from Mesh.sample's point location (a dense scan, then
bisection of every transition), and the field along the ray is the analytic one."""

import numpy as np
import pytest

import amrstitch

import amr_cases

TF_RGBA = np.array([[1.0, 0.2, 0.0, 0.02], [0.1, 0.5, 1.0, 0.4]])


def linear_tf():
    # Linear in the value over the whole range of the field: a smooth integrand.
    return amrstitch.TransferFunction(TF_RGBA, -4.0, 6.0, unit=1.0)


def layout(name):
    if name == "nan_region":
        boxes, ratios = amr_cases.case_boxes("lshape_r2")
        h = amr_cases.build(boxes, ratios)
        arrays = []
        for level in range(h.num_levels):
            for b, (lo, hi) in enumerate(h.boxes(level)):
                a = np.array(h.data(level, b))
                if level == 1:
                    # A block of "no data" cells inside the fine box.
                    a[2:5, 1:4, 3:6] = np.nan
                arrays.append((level, tuple(lo), tuple(hi), a))
        return amrstitch.Hierarchy.from_arrays(h.origin, h.dx(0)[0], h.ratios, arrays)
    return amr_cases.case(name)


def cameras(h, size=18):
    lo, hi = amr_cases.dual_domain(h)
    c = (lo + hi) / 2
    e = float(np.max(hi - lo))
    return {
        "persp": amrstitch.Camera.look_at(
            c + np.array([1.3, -1.9, 1.1]) * e, c, (0, 0, 1), 42, size, size
        ),
        "ortho": amrstitch.Camera.orthographic(
            c + np.array([-1.5, -0.8, -1.7]) * e, c, (0, 0, 1), 1.4 * e, size, size
        ),
    }


def rays(cam):
    o = np.zeros((cam.height, cam.width, 3))
    d = np.zeros_like(o)
    tmin = np.zeros((cam.height, cam.width))
    for y in range(cam.height):
        for x in range(cam.width):
            ro, rd, t0, _ = cam.ray(x, y)
            o[y, x], d[y, x], tmin[y, x] = ro, rd, t0
    return o.reshape(-1, 3), d.reshape(-1, 3), tmin.ravel()


def inside_intervals(mesh, o, d, t0, t1, scan=1000):
    """Per ray, the t intervals where Mesh.sample is a number (inside a cell with data):
    a dense scan finds the transitions, bisection places each to 1e-13."""
    ts = np.linspace(t0, t1, scan)  # (scan, R)
    pts = o[None] + ts[..., None] * d[None]
    ok = np.isfinite(mesh.sample(pts.reshape(-1, 3))).reshape(scan, -1)
    out = [[] for _ in range(o.shape[0])]
    k, r = np.nonzero(ok[1:] != ok[:-1])
    a, b = ts[k, r], ts[k + 1, r]
    left = ok[k, r]
    for _ in range(60):
        m = 0.5 * (a + b)
        mo = np.isfinite(mesh.sample(o[r] + m[:, None] * d[r]))
        same = mo == left
        a = np.where(same, m, a)
        b = np.where(same, b, m)
    edge = 0.5 * (a + b)
    for ray in range(o.shape[0]):
        sel = r == ray
        marks = [(t0[ray], ok[0, ray])] + list(zip(edge[sel], ~left[sel], strict=True))
        marks.append((t1[ray], False))
        for (ta, inside), (tb, _) in zip(marks[:-1], marks[1:], strict=True):
            if inside and tb > ta:
                out[ray].append((ta, tb))
    return out


def truth_image(mesh, cam, tf, field, n_per_unit=20000):
    """Emission-absorption of the analytic field over each ray's inside intervals (fine
    midpoint sums with the transfer function's slab opacity)."""
    o, d, tmin = rays(cam)
    t1 = tmin + 20.0 * float(np.max(np.abs(o - o.mean(0)))) + 10.0
    # Start the scan near the data: the dual box, padded by a coarse cell.
    lo, hi = amr_cases.dual_domain(mesh_h(mesh))
    pad = 2 * mesh_h(mesh).dx(0)[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        ta = (lo - pad - o) / d
        tb = (hi + pad - o) / d
    near = np.maximum(np.nanmax(np.minimum(ta, tb), axis=1), tmin)
    far = np.minimum(np.nanmin(np.maximum(ta, tb), axis=1), t1)
    hit = far > near
    out = np.zeros((o.shape[0], 4))
    spans = inside_intervals(mesh, o[hit], d[hit], near[hit], far[hit])
    for ray, iv in zip(np.nonzero(hit)[0], spans, strict=True):
        T, E = 1.0, np.zeros(3)
        for a, b in iv:
            n = max(8, int((b - a) * n_per_unit))
            ds = (b - a) / n
            t = a + (np.arange(n) + 0.5) * ds
            p = o[ray] + t[:, None] * d[ray]
            rgba = tf(field(p[:, 0], p[:, 1], p[:, 2]))
            op = -np.expm1(ds / tf.unit * np.log1p(-rgba[:, 3]))
            trans = np.concatenate([[1.0], np.cumprod(1 - op)[:-1]])
            E += T * (trans[:, None] * op[:, None] * rgba[:, :3]).sum(0)
            T *= np.prod(1 - op)
        out[ray, :3], out[ray, 3] = E, 1 - T
    return out.reshape(cam.height, cam.width, 4)


_HIERARCHY = {}


def mesh_h(mesh):
    return _HIERARCHY[id(mesh)]


LAYOUTS = ["lshape_r2", "lshape_r3", "lshape_r4", "mixed_2_4", "boundary", "nan_region"]


@pytest.mark.parametrize("name", LAYOUTS)
def test_linear_field_renders_to_its_analytic_integral(name):
    h = layout(name)
    mesh = amrstitch.Mesh(h)
    _HIERARCHY[id(mesh)] = h
    tf = linear_tf()
    for cname, cam in cameras(h).items():
        truth = truth_image(mesh, cam, tf, amr_cases.linear_field)
        got = amrstitch.render_image(
            mesh, cam, tf, quality="reference", image_dtype="float64", check_watertight=True
        )
        assert got.stats["unchained_pixels"] == 0
        err = np.abs(got.image - truth).max()
        assert err < 1e-7, (name, cname, err)


@pytest.mark.parametrize("name", ["boundary", "lshape_r3", "mixed_2_4", "nan_region"])
def test_length_inside_rendered_volume_is_length_inside_mesh(name):
    """Uniform opacity: 1 - alpha = (1 - A)^L gives each ray's rendered length L, which
    must equal its length inside the mesh's cells with data, outer boundary included."""
    h = layout(name)
    mesh = amrstitch.Mesh(h)
    _HIERARCHY[id(mesh)] = h
    A = 0.3
    tf = amrstitch.TransferFunction(np.array([[1.0, 1.0, 1.0, A]] * 2), -100.0, 100.0)
    for cname, cam in cameras(h).items():
        got = amrstitch.render_image(
            mesh, cam, tf, image_dtype="float64", check_watertight=True, faces="exact"
        )
        assert got.stats["unchained_pixels"] == 0
        rendered = np.log1p(-got.image[..., 3]) / np.log1p(-A)
        o, d, tmin = rays(cam)
        lo, hi = amr_cases.dual_domain(h)
        pad = 2 * h.dx(0)[0]
        with np.errstate(divide="ignore", invalid="ignore"):
            ta, tb = (lo - pad - o) / d, (hi + pad - o) / d
        near = np.maximum(np.nanmax(np.minimum(ta, tb), axis=1), tmin)
        far = np.nanmin(np.maximum(ta, tb), axis=1)
        length = np.zeros(o.shape[0])
        hit = far > near
        spans = inside_intervals(mesh, o[hit], d[hit], near[hit], far[hit])
        length[hit] = [sum(b - a for a, b in iv) for iv in spans]
        err = np.abs(rendered - length.reshape(rendered.shape)).max()
        assert err < 1e-9, (name, cname, err)
        # The faces matter here: the triangle split is off by a visible amount.
        if name == "boundary":
            tri = amrstitch.render_image(mesh, cam, tf, image_dtype="float64", faces="triangles")
            tri_len = np.log1p(-tri.image[..., 3]) / np.log1p(-A)
            assert np.abs(tri_len - length.reshape(rendered.shape)).max() > 1e-3


def test_triangle_split_chains_on_the_watertightness_cases():
    """The faster knob, faces="triangles", still chains in every pass of every order on
    layouts whose fine boxes stay inside the coarse dual box, also for rays along the
    lattice planes (exact faces, the default, are checked in test_render_watertight)."""
    from test_render_cases import constant_tf, dual_box
    from test_render_watertight import HIERARCHIES, cameras

    tf = constant_tf(0.3)
    for name, make in HIERARCHIES.items():
        h = make(1.0)
        mesh = amrstitch.Mesh(h)
        for cname, cam in cameras(*dual_box(h)).items():
            for order in ("top-down", "bottom-up"):
                for p in amrstitch.render(
                    mesh, cam, tf, order=order, faces="triangles", check_watertight=True
                ):
                    assert p.stats["unchained_pixels"] == 0, (name, cname, order, p.levels)


def test_chain_check_sees_the_outer_boundary():
    """The chain check of a complete pass covers the mesh's true outer boundary: where
    fine boxes reach past the coarse dual box, the triangle split leaves gaps and
    overhangs against the bilinear faces, and the check reports those pixels; exact
    faces give none. A chain that ends at the ray's own limit (a depth) is no crack."""
    from test_render_cases import dual_box
    from test_render_watertight import cameras as lattice_cameras

    h = layout("boundary")
    mesh = amrstitch.Mesh(h)
    tf = amrstitch.TransferFunction(np.array([[1.0, 1.0, 1.0, 0.3]] * 2), -100.0, 100.0)
    flagged = 0
    for cname, cam in lattice_cameras(*dual_box(h), size=24).items():
        exact = amrstitch.render_image(mesh, cam, tf, check_watertight=True)
        assert exact.stats["unchained_pixels"] == 0, cname
        tri = amrstitch.render_image(mesh, cam, tf, faces="triangles", check_watertight=True)
        flagged += tri.stats["unchained_pixels"]
        o, _, _ = rays(cam)
        lo, hi = amr_cases.dual_domain(h)
        mid_t = np.linalg.norm((lo + hi) / 2 - o, axis=1).reshape(cam.height, cam.width)
        cut = amrstitch.render_image(mesh, cam, tf, depth=mid_t, check_watertight=True)
        assert cut.stats["unchained_pixels"] == 0, cname
        assert (cut.image[..., 3] < exact.image[..., 3] - 1e-3).any()  # the depth did cut
    assert flagged > 0  # 10 pixels over the 6 views when this test was written
