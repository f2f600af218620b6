"""integration="preintegrated" (native/src/core/preintegration.h) against the independent
reference integrator (tests/oracle.py), plus the consistency checks every render path
keeps (the orders agree, reuse is bit for bit, ray ranges compose).

With samples_per_cell pieces per crossing, the pieces' errors (the value taken as linear
along a piece, the colour's place inside it) are second order in the piece length like
the midpoint rule's, so the oracle tolerance of oracle_cases.py applies unchanged at 32
pieces; where the transfer function is sharp, few pieces beat as many samples (and
many samples converge faster than many pieces: see the sharp-band test).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import oracle
import pytest
from oracle_cases import FLOAT32, View, camera, hierarchy, mesh, oracle_step, reference, tolerance
from oracle_cases import transfer as view_transfer

import amrstitch
from amrstitch.render import render_settings

from amr_cases import CASES


def _render(v: View, tf: amrstitch.TransferFunction | None = None, **kw) -> amrstitch.RenderPass:
    args = dict(
        level_opacity=list(v.level_opacity) or None,
        level_saturation=list(v.level_saturation) or None,
        order=v.order,
        samples_per_cell=v.samples,
        mapping=v.mapping,
        integration="preintegrated",
        background=v.background,
        progressive=v.pass_index >= 0,
    )
    args.update(kw)
    passes = list(amrstitch.render(mesh(v.data), camera(v), tf or view_transfer(v), **args))
    return passes[v.pass_index]


def _diff(v: View, **kw) -> float:
    return float(np.abs(_render(v, **kw).image - reference(v).image).max())


@pytest.mark.parametrize("name", CASES)
def test_generated_layout_matches_oracle(name):
    v = View(name)
    diff = _diff(v)
    assert diff <= tolerance(v), (name, diff, tolerance(v))


@pytest.mark.parametrize(
    "v",
    [
        View("lshape_r4", scale="log"),
        View(
            "mixed_2_4",
            order="bottom-up",
            pass_index=1,
            level_opacity=(0.4, 1.6, 0.7),
            level_saturation=(0.2, 1.0, 3.0),
        ),
        View("mixed_2_4", pass_index=0),
        View("lshape_r2", background=(0.2, 0.3, 0.4, 1.0)),
    ],
    ids=["log-scale", "level-weights", "top-down-pass-0", "background"],
)
def test_scales_weights_and_passes_match_oracle(v):
    diff = _diff(v)
    assert diff <= tolerance(v), (v, diff, tolerance(v))


def test_error_falls_with_the_pieces():
    v = View("mixed_2_4")
    errors = [_diff(dataclasses.replace(v, samples=n)) for n in (1, 4, 16)]
    # Second order: 16x less error per 4x more pieces; asserted loosely, at 6x.
    assert errors[0] > 6 * errors[1] > 36 * errors[2], errors


def _sharp_tf(v: View) -> amrstitch.TransferFunction:
    """Two opacity bands 1/50 of the value range wide: iso-surface-like shells that
    midpoint samples cross between their samples, the case pre-integration is for."""
    base = view_transfer(v)
    s = np.linspace(0.0, 1.0, 512)
    rgba = np.empty((512, 4))
    rgba[:, 0], rgba[:, 1], rgba[:, 2] = 0.2 + 0.8 * s, 0.5, 1.0 - s
    rgba[:, 3] = 0.9 * (np.exp(-(((s - 0.4) / 0.01) ** 2)) + np.exp(-(((s - 0.7) / 0.01) ** 2)))
    return amrstitch.TransferFunction(np.clip(rgba, 0, 1), base.vmin, base.vmax, unit=base.unit)


def test_sharp_transfer_function_needs_fewer_pieces_than_samples():
    v = View("mixed_2_4")
    tf = _sharp_tf(v)
    h = hierarchy(v.data)
    # The oracle resolves the bands with a step 8x finer than the usual one.
    ref = oracle.render(oracle.mesh_scene(h), camera(v), tf, oracle_step(v) / 8)
    tol = 4 * float(ref.error.max()) + FLOAT32

    def err(integration: str, n: int) -> float:
        img = _render(v, tf, samples_per_cell=n, integration=integration).image
        return float(np.abs(img - ref.image).max())

    # Few pieces beat as many samples and more: one piece is closer than two samples,
    # eight pieces closer than eight samples (measured 0.073 / 0.32, 0.0086 / 0.018).
    assert err("preintegrated", 1) < err("samples", 2)
    assert err("preintegrated", 8) < err("samples", 8)
    # Converged, slower than the samples once they resolve the bands: a piece that
    # crosses a band narrower than itself gets the band's depth from the value's slope
    # across the piece (a first-order error), where a fine midpoint rule is second order.
    assert err("preintegrated", 256) <= tol, (err("preintegrated", 256), tol)


def test_orders_agree_and_reuse_is_bit_for_bit():
    v = View("mixed_2_4", samples=2)
    top = _render(v, order="top-down")
    bottom = _render(v, order="bottom-up")
    assert np.array_equal(top.image, bottom.image)
    args = (mesh(v.data), camera(v), view_transfer(v))
    kw = dict(integration="preintegrated", samples_per_cell=2, image_dtype="float64")
    passes = list(amrstitch.render(*args, **kw))
    fresh = list(amrstitch.render(*args, **kw, reuse_memory_mb=0))
    assert passes[-1].stats["reused_segments"] > 0
    for a, b in zip(passes, fresh, strict=True):
        assert np.array_equal(a.image, b.image)
    # The images are not those of the Riemann sums.
    samples = amrstitch.render_image(mesh(v.data), camera(v), view_transfer(v), samples_per_cell=2)
    assert np.abs(samples.image - top.image).max() > 1e-4


def test_depth_layers_compose_to_the_whole_image():
    # Pieces cut at a per-pixel depth: front over back is the unlimited image (the
    # optical depths add exactly; the colour's place inside a cut piece is the model's).
    v = View("mixed_2_4", samples=2)
    cam, tf = camera(v), view_transfer(v)
    h = hierarchy(v.data)
    scene = oracle.mesh_scene(h)
    t0, t1 = oracle.clip_to_box(oracle.camera_rays(cam), scene.lo, scene.hi)
    depth = np.where(t1 > t0, t0 + 0.45 * (t1 - t0), np.inf)
    kw = dict(integration="preintegrated", samples_per_cell=2, image_dtype="float64")
    whole = amrstitch.render_image(mesh(v.data), cam, tf, **kw).image
    front = amrstitch.render_image(mesh(v.data), cam, tf, depth=depth, **kw).image
    back_clip = np.stack([depth, np.full_like(depth, np.inf)], axis=-1)
    back = amrstitch.render_image(mesh(v.data), cam, tf, clip=back_clip, **kw).image
    over = front + (1.0 - front[..., 3:4]) * back
    assert np.abs(whole[..., 3] - over[..., 3]).max() < 1e-12
    assert np.abs(whole - over).max() < 2e-3
    assert np.abs(front - whole).max() > 1e-2  # the cut matters


def test_bad_integration_names_are_refused_and_reference_overrides():
    v = View("lshape_r2")
    with pytest.raises(ValueError, match="integration"):
        amrstitch.render_image(mesh(v.data), camera(v), view_transfer(v), integration="exact")
    s = render_settings(camera(v), integration="preintegrated", quality="reference")
    assert s.integration == amrstitch._core.Integration.SAMPLES
