"""Mutation check: do the oracle and golden-image tests catch small planted renderer bugs?

    .venv/bin/python bench/mutations.py            # every mutation (slow: one rebuild each)
    .venv/bin/python bench/mutations.py --list     # names and what each one plants
    .venv/bin/python bench/mutations.py --only yz_swap newton_1 --keep

For each mutation: copy native/ into a temporary folder (once), apply one precise text
replacement to one core source file, rebuild the _core module there (CMake + Ninja,
Release, like `.ci/dev.sh devbuild`, incremental between mutations), and run the fast
image tests against that build (PYTHONPATH pointing at the copy's python package). A
mutation is *killed* when the tests fail (or crash, or time out), and *survives* when
they pass. The unmutated copy is built and tested first: if the tests fail there, the
run stops. Exit status 0 only if every mutation was killed; a replacement whose text is
not found exactly once fails loudly (the core was refactored: update the pattern).
tests/test_mutation_patterns.py checks all patterns against the current source on
every test run, so they cannot rot silently.
"""

from __future__ import annotations

import argparse
import filecmp
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NATIVE = ROOT / "native"
CORE = NATIVE / "src" / "core"
# The image tests that decide; -x stops at the first failure (one failure kills).
TESTS = [
    "tests/test_render_oracle.py",
    "tests/test_golden.py",
    "tests/test_render_levels.py",
    "tests/test_render_preintegrated.py",
    "tests/test_render_float32.py",
]


@dataclass(frozen=True)
class Mutation:
    name: str
    file: str  # relative to native/src/core
    old: str
    new: str
    what: str


# Left out on purpose: skipping tetrahedra (no layout makes them: 343 random proper-
# nested 2-level layouts at ratios 2-4 gave none, nor do the test cases or shared data);
# dropping the Newton clamp to [0, 1] (it only matters for points outside the cell,
# i.e. in the slivers of today's triangle-split faces: an equivalent mutant once exact
# faces land; it survived, max effect below the tests' resolution); keeping a cut
# segment's far end (t1 past the depth limit: the image is the same, since its T and E
# come from the cut Riemann slabs; it survived as the equivalent mutant it is);
# not cutting runs at the holes the next pass fills (PassItem::split_holes: the images
# stay, pass k + 1 only marches the regions again; tests/test_render_reuse.py's work
# test catches it); widening Camera::pixel_bounds (the old margin of a pixel or two:
# same images, only slower; native/tests/test_pixel_bounds.cpp catches it).
MUTATIONS = [
    Mutation(
        "cut_keeps_finer_levels",
        "pass_plan.cpp",
        "(level >= pl.coarsest && level <= pl.finest && removed_at > pl.mesh_finest)",
        "(level >= pl.coarsest && removed_at > pl.mesh_finest)",
        "bottom-up passes with levels left out draw the cells of the levels left out",
    ),
    Mutation(
        "cell_pixels_first_corner",
        "view_levels.cpp",
        "if (d < dmin) {",
        "if (d < dmin && c == 0) {",
        "the per-view level choice measures cells at a box's first corner, not its nearest",
    ),
    Mutation(
        "pixel_bounds_too_tight",
        "camera.cpp",
        "std::ceil(v - 0.5 - margin(v))",
        "std::ceil(v - 0.5 + 0.25)",
        "cells are not projected onto pixels whose centre lies within a quarter pixel of "
        "their left or upper screen bound",
    ),
    Mutation(
        "preintegration_unattenuated",
        "preintegration.h",
        "const double w = acc.T * o / m[0];",
        "const double w = o / m[0];",
        "a pre-integrated piece's emission is not attenuated by what lies in front of it",
    ),
    Mutation(
        "preintegration_mean_at_end",
        "preintegration.cpp",
        "out = at(0.5 * (fa + fb));",
        "out = at(fa);",
        "a piece inside one table cell takes the integrand at its front end, not its middle",
    ),
    Mutation(
        "preintegration_cumulative_doubled",
        "preintegration.cpp",
        "cum_[j - 1][k] + 0.5 * step_ * (g_[j - 1][k] + g_[j][k])",
        "cum_[j - 1][k] + step_ * (g_[j - 1][k] + g_[j][k])",
        "the cumulative integrals count every table cell twice (pieces across cells)",
    ),
    Mutation(
        "preintegration_range_uncut",
        "integrate.h",
        "hi = std::min(b, r.cut1);",
        "hi = b;",
        "depth: a pre-integrated piece that a depth limit passes through is not cut",
    ),
    # --- float32 value storage ---
    Mutation(
        "float32_box_offset_halved",
        "hierarchy.cpp",
        "v.f32 = values32_.data() + offset;",
        "v.f32 = values32_.data() + offset / 2;",
        "float32 storage: a box's values are looked up at half their offset",
    ),
    Mutation(
        "float32_rounded_towards_zero",
        "hierarchy.cpp",
        "out32[at + i] = static_cast<float>(x);",
        "out32[at + i] = std::nextafter(static_cast<float>(x), 0.0f);",
        "float32 storage: values rounded towards zero instead of to nearest",
    ),
    # --- the three bugs of issue 11 ---
    Mutation(
        "yz_swap",
        "integrate.h",
        "sh.shade(trilinear(v, u[0], u[1], u[2]), c);",
        "sh.shade(trilinear(v, u[0], u[2], u[1]), c);",
        "y and z interpolation weights swapped in integrate_box",
    ),
    Mutation(
        "newton_1",
        "integrate.cpp",
        "for (int it = 0; it < 12; ++it) {",
        "for (int it = 0; it < 1; ++it) {",
        'Newton solve of mapping="exact" cut from 12 iterations to 1',
    ),
    Mutation(
        "back_to_front",
        "composite.h",
        "for (const Segment* s = b; s < e; ++s) acc.merge(s->T, s->E);",
        "for (const Segment* s = e; s-- > b;) acc.merge(s->T, s->E);",
        "each pixel's segments composited back to front",
    ),
    # --- ray/cell geometry ---
    Mutation(
        "edge_sign",
        "ray_cell.cpp",
        "V = -V;  // edge c -> a is the canonical a -> c reversed",
        "V = +V;  // edge c -> a is the canonical a -> c reversed",
        "wrong sign of one edge function (barycentric weight of a triangle hit)",
    ),
    Mutation(
        "front_back_swap",
        "ray_cell.cpp",
        "const double outward_det = tr.odd ? -det : det;",
        "const double outward_det = tr.odd ? det : -det;",
        "entry and exit faces of general cells swapped",
    ),
    Mutation(
        "tri_param",
        "ray_cell.cpp",
        "for (int k = 0; k < 3; ++k) h.s[k] = ba * pa[k] + bb * pb[k] + bc * pc[k];",
        "for (int k = 0; k < 3; ++k) h.s[k] = bb * pa[k] + ba * pb[k] + bc * pc[k];",
        "cube parameters of a face hit from permuted barycentrics",
    ),
    # --- box bounds, DDA ---
    Mutation(
        "region_box_short",
        "segment_emit.cpp",
        "rbox = lattice_box(h, r.level, r.cubes.lo, plus1(r.cubes.hi));",
        "rbox = lattice_box(h, r.level, r.cubes.lo, r.cubes.hi);",
        "off by one: a regular region's lattice box one cube short on its high side",
    ),
    Mutation(
        "hole_box_short",
        "pass_plan.cpp",
        "hi.box = lattice_box(h, it.level, hb.lo, plus1(hb.hi));",
        "hi.box = lattice_box(h, it.level, hb.lo, hb.hi);",
        "off by one: a hole of a region one cube short (coarse cubes drawn under fine ones)",
    ),
    Mutation(
        "dda_stop_early",
        "region_march.cpp",
        "if (c[m] < R.clo[m] || c[m] > R.chi[m]) break;",
        "if (c[m] < R.clo[m] || c[m] >= R.chi[m]) break;",
        "off by one: the region march stops one cube before the high bound",
    ),
    Mutation(
        "group_exit_one_cube_late",
        "region_march.cpp",
        "edge[k] = step[k] > 0 ? std::min(g0 + kGroup - 1, R.chi[k]) : g0;",
        "edge[k] = step[k] > 0 ? std::min(g0 + kGroup, R.chi[k]) : g0;",
        "off by one: a transparent group's exit plane one cube late (its neighbour skipped)",
    ),
    Mutation(
        "own_corner_7_looked_up_below",
        "mesh.cpp",
        "out.ref[c] = own >> c & 1 ? hierarchy_->find(l, p, hint) : CellRef{};",
        "out.ref[c] = (own & 0x7f) >> c & 1 ? hierarchy_->find(l, p, hint) : CellRef{};",
        "wrong corner: an explicit cell's corner 7 taken from the coarser level",
    ),
    Mutation(
        "block_stride",
        "region_march.cpp",
        "return make_march(h, b.level, b.cubes, blocks.data(b), b.cubes.lo, b.cubes.extent(0) + 1,",
        "return make_march(h, b.level, b.cubes, blocks.data(b), b.cubes.lo, b.cubes.extent(0),",
        "off by one: a dual block's corner values read with the cube count as row stride",
    ),
    # --- segments and sampling ---
    Mutation(
        "drop_run_after_hole",
        "segment_emit.cpp",
        "march_piece(pix, ray, cur, run_end, rc, sh, 0, sink);",
        "if (ci == 0 || ci < cuts_.size()) march_piece(pix, ray, cur, run_end, rc, sh, 0, sink);",
        "dropped segment: the run of a region after its last hole",
    ),
    Mutation(
        "drop_cell_hit",
        "segment_emit.cpp",
        """for (int k = 0; k < n; ++k) {
                if (hits[k].t1 <= hits[k].t0) {""",
        """for (int k = 0; k + 1 < n; ++k) {
                if (hits[k].t1 <= hits[k].t0) {""",
        "dropped segment: the last hit of every stitch cell",
    ),
    Mutation(
        "box_left_riemann",
        "integrate.h",
        "const double t = ta + (i + 0.5) * ds;",
        "const double t = ta + i * ds;",
        "box cells sampled at the start of each step, not its midpoint (one at a time and batched)",
    ),
    # Under mapping="exact" this only moves Newton's first guess (equivalent there); under
    # "linear" it hides in the LINEAR allowance of the generated layouts, and is caught
    # where that mapping is exact (test_stitch_cells_are_sampled_at_slab_midpoints).
    Mutation(
        "cell_right_riemann",
        "integrate.cpp",
        "const double f = (i + 0.5) / n;",
        "const double f = (i + 1.0) / n;",
        'general cells sampled at the end of each slab, not its midpoint (mapping="linear")',
    ),
    # The region march shades its crossings in batches (sample_batch.h): the same
    # mistakes planted there.
    Mutation(
        "batch_yz_swap",
        "sample_batch.cpp",
        "trilinear(Lane{v_, l}, u_[0][l], u_[1][l], u_[2][l])",
        "trilinear(Lane{v_, l}, u_[0][l], u_[2][l], u_[1][l])",
        "y and z interpolation weights swapped in the region march's batched samples",
    ),
    Mutation(
        "batch_unattenuated",
        "sample_batch.cpp",
        "const double w = acc.T * o[l];",
        "const double w = o[l];",
        "a batched sample's emission not attenuated by the transparency in front of it",
    ),
    Mutation(
        "batch_log_series_everywhere",
        "sample_batch.cpp",
        "if (live[l] && a < 1.0 && !(a < kLogSeriesBelow)) lg[l] = std::log(1.0 - a);",
        "if (live[l] && a < 1.0 && !(a < 1.0)) lg[l] = std::log(1.0 - a);",
        "batched samples take log1p's four-term series at every alpha, not below 1e-3 only",
    ),
    Mutation(
        "no_attenuation",
        "segment.h",
        "const double w = T * o;",
        "const double w = o;",
        "emission of a sample not attenuated by the transparency in front of it",
    ),
    # --- level transfer functions ---
    Mutation(
        "level_weight_shift",
        "render_settings.h",
        "const size_t l = static_cast<size_t>(level);",
        "const size_t l = static_cast<size_t>(level + 1);",
        "wrong level weight: each level styled with the next finer level's weights",
    ),
    Mutation(
        "saturation_unscaled",
        "transfer_function.h",
        "const double target = std::min(1.0, sat * s.saturation);",
        "const double target = std::min(1.0, s.saturation);",
        "saturation weight replaces the saturation instead of scaling it",
    ),
    Mutation(
        "opacity_weight_squared",
        "transfer_function.h",
        "if (s.opacity != 1.0) c[3] = std::min(1.0, s.opacity * c[3]);",
        "if (s.opacity != 1.0) c[3] = std::min(1.0, s.opacity * s.opacity * c[3]);",
        "level opacity weight applied twice",
    ),
    # --- transfer function and camera ---
    Mutation(
        "log_natural",
        "transfer_function.h",
        "if (log_) x = value > 0 ? std::log10(value) : -INFINITY;",
        "if (log_) x = value > 0 ? std::log(value) / std::log(10.5) : -INFINITY;",
        "log scale with the wrong base",
    ),
    Mutation(
        "unit_inverted",
        "render_settings.h",
        "sh.inv_unit = 1.0 / tf.unit();",
        "sh.inv_unit = tf.unit();",
        "opacity unit used as its inverse",
    ),
    Mutation(
        "pixel_corner",
        "camera.cpp",
        "const double x = (px + 0.5) / width_ * 2.0 - 1.0;",
        "const double x = (px + 0.0) / width_ * 2.0 - 1.0;",
        "rays through a pixel's corner, not its centre (x)",
    ),
    # --- which cells a pass draws ---
    Mutation(
        "skip_pyramids",
        "pass_plan.cpp",
        "if (!cell_in_pass(pl, c.level, c.removed_at)) continue;",
        "if (!cell_in_pass(pl, c.level, c.removed_at) || c.shape == CellShape::Pyramid) continue;",
        "skipped stitch shape: pyramids",
    ),
    Mutation(
        "skip_prisms",
        "pass_plan.cpp",
        "if (!cell_in_pass(pl, c.level, c.removed_at)) continue;",
        "if (!cell_in_pass(pl, c.level, c.removed_at) || c.shape == CellShape::Prism) continue;",
        "skipped stitch shape: prisms",
    ),
    Mutation(
        "skip_hexahedra",
        "pass_plan.cpp",
        "if (!cell_in_pass(pl, c.level, c.removed_at)) continue;",
        "if (!cell_in_pass(pl, c.level, c.removed_at) || c.shape == CellShape::Hexahedron) "
        "continue;",
        "skipped stitch shape: deformed hexahedra",
    ),
    Mutation(
        "skip_other",
        "pass_plan.cpp",
        "if (!cell_in_pass(pl, c.level, c.removed_at)) continue;",
        "if (!cell_in_pass(pl, c.level, c.removed_at) || c.shape == CellShape::Other) continue;",
        "skipped stitch shape: 7-corner cells at concave corners",
    ),
    Mutation(
        "skip_split",
        "pass_plan.cpp",
        "if (!cell_in_pass(pl, c.level, c.removed_at)) continue;",
        "if (!cell_in_pass(pl, c.level, c.removed_at) || c.split()) continue;",
        "skipped stitch shape: the pyramids of folded cubes (ratio 3 and 4)",
    ),
    Mutation(
        "skip_blocks",
        "pass_plan.cpp",
        "if (!cell_in_pass(pl, b.level, b.removed_at)) continue;",
        "if (!cell_in_pass(pl, b.level, b.removed_at) || b.level > 0) continue;",
        "dual blocks (borders between touching boxes) of fine levels not drawn",
    ),
    Mutation(
        "holes_in_last_pass",
        "pass_plan.cpp",
        "it.skip_holes = r.level < pl.finest && !r.holes.empty();",
        "it.skip_holes = r.level + 1 < pl.finest && !r.holes.empty();",
        "top-down: a region does not skip the holes the next level fills",
    ),
    Mutation(
        "bottom_up_level",
        "pass_plan.cpp",
        "(level >= pl.coarsest && level <= pl.finest && removed_at > pl.mesh_finest);",
        "(level > pl.coarsest && level <= pl.finest && removed_at > pl.mesh_finest);",
        "bottom-up: the pass's coarsest level's stitch cells left out",
    ),
    # --- progressive reuse (pass_reuse.h) ---
    Mutation(
        "reuse_hole_pieces_stored",
        "pass_reuse.cpp",
        "if (next_keeps[s->source] && !(s->flags & Segment::kHolePiece)) {",
        "if (next_keeps[s->source]) {",
        "reuse: a region's pieces inside its holes kept beside the finer cells filling them",
    ),
    Mutation(
        "split_pieces_unmarked",
        "segment_emit.cpp",
        "Segment::kHolePiece, sink);",
        "0, sink);",
        "reuse: the pieces of a split run inside holes not marked, so kept in the next pass",
    ),
    Mutation(
        "background_unattenuated",
        "composite.h",
        "out[0] = static_cast<T>(acc.E[0] + acc.T * bg[0]);",
        "out[0] = static_cast<T>(acc.E[0] + bg[0]);",
        "background red not attenuated by the volume in front",
    ),
    # --- depth limits ---
    Mutation(
        "depth_slab_uncut",
        "integrate.h",
        "const double lo = a < r.cut0 ? r.cut0 : a, hi = b > r.cut1 ? r.cut1 : b;",
        "const double lo = a < r.cut0 ? r.cut0 : a, hi = b;",
        "depth: the Riemann slab a depth limit passes through is not cut",
    ),
]


def check_patterns(core: Path = CORE) -> list[str]:
    """Problems with the mutation list against the sources in `core` (empty: all apply)."""
    problems = []
    names = [m.name for m in MUTATIONS]
    for n in {n for n in names if names.count(n) > 1}:
        problems.append(f"duplicate mutation name {n}")
    for m in MUTATIONS:
        path = core / m.file
        if not path.exists():
            problems.append(f"{m.name}: {m.file} does not exist")
            continue
        count = path.read_text().count(m.old)
        if count != 1:
            problems.append(f"{m.name}: pattern found {count} times in {m.file} (need 1)")
        if m.old == m.new:
            problems.append(f"{m.name}: replacement equals the pattern")
    return problems


def run(cmd: list[str], cwd: Path, env=None, timeout=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        cmd, cwd=cwd, env=env, timeout=timeout, capture_output=True, text=True, check=False
    )


def build(src: Path, build_dir: Path, python: str, jobs: int) -> tuple[bool, str]:
    """(Re)build _core of the copy at src and drop it into its python package."""
    if not (build_dir / "build.ninja").exists():
        import pybind11

        r = run(
            [
                "cmake",
                "-S",
                str(src),
                "-B",
                str(build_dir),
                "-G",
                "Ninja",
                "-DCMAKE_BUILD_TYPE=Release",
                "-DAMRSTITCH_WERROR=OFF",  # a mutation may leave a variable unused
                f"-DPython_EXECUTABLE={python}",
                f"-Dpybind11_DIR={pybind11.get_cmake_dir()}",
            ],
            cwd=src,
        )
        if r.returncode != 0:
            return False, r.stdout + r.stderr
    r = run(["cmake", "--build", str(build_dir), "-j", str(jobs)], cwd=src)
    if r.returncode != 0:
        return False, r.stdout[-4000:] + r.stderr[-4000:]
    for so in (src / "python" / "amrstitch").glob("_core*.so"):
        so.unlink()
    for so in build_dir.glob("_core*.so"):
        shutil.copy2(so, src / "python" / "amrstitch" / so.name)
    return True, ""


def run_tests(pkg: Path, python: str, timeout: float, extra: list[str]) -> tuple[str, float, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(pkg)
    env["AMRSTITCH_GOLDEN_OUT"] = str(pkg.parent / "golden-out")
    cmd = [python, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *TESTS, *extra]
    t0 = time.perf_counter()
    try:
        r = run(cmd, cwd=ROOT, env=env, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout", time.perf_counter() - t0, ""
    dt = time.perf_counter() - t0
    tail = (r.stdout + r.stderr).strip().splitlines()
    return ("pass" if r.returncode == 0 else "fail"), dt, "\n".join(tail[-15:])


def sync_tree(src: Path, dst: Path) -> None:
    """Copy native/ into dst, rewriting only files whose content differs (so an
    incremental build stays incremental)."""
    skip = shutil.ignore_patterns("_core*.so", "__pycache__", "*.egg-info", "build")
    for root, dirs, files in os.walk(src):
        rel = Path(root).relative_to(src)
        dirs[:] = [d for d in dirs if d not in skip(root, dirs)]
        (dst / rel).mkdir(parents=True, exist_ok=True)
        for f in set(files) - set(skip(root, files)):
            a, b = Path(root) / f, dst / rel / f
            if not b.exists() or not filecmp.cmp(a, b, shallow=False):
                shutil.copy2(a, b)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="+", help="run only these mutations")
    ap.add_argument("--list", action="store_true", help="list the mutations and exit")
    ap.add_argument("--keep", action="store_true", help="keep the temporary build folder")
    ap.add_argument("--workdir", type=Path, help="build here and keep it (reused next time)")
    ap.add_argument("--jobs", type=int, default=2, help="build jobs (default 2)")
    ap.add_argument("--skip", nargs="+", default=[], help="leave these mutations out")
    ap.add_argument(
        "--no-baseline", action="store_true", help="do not test the unmutated build first"
    )
    ap.add_argument("--timeout", type=float, default=900, help="seconds per test run")
    ap.add_argument("--pytest", nargs=argparse.REMAINDER, default=[], help="extra pytest args")
    args = ap.parse_args(argv)
    if args.list:
        for m in MUTATIONS:
            print(f"{m.name:24s} {m.file:22s} {m.what}")
        return 0
    problems = check_patterns()
    if problems:
        print("mutation patterns do not match the current core:", *problems, sep="\n  ")
        return 2
    chosen = MUTATIONS
    if args.only:
        unknown = set(args.only) - {m.name for m in MUTATIONS}
        if unknown:
            print("unknown mutations:", *sorted(unknown))
            return 2
        chosen = [m for m in MUTATIONS if m.name in args.only]
    chosen = [m for m in chosen if m.name not in args.skip]
    python = sys.executable
    if args.workdir:
        args.keep = True
        args.workdir.mkdir(parents=True, exist_ok=True)
    tmp = (
        args.workdir.resolve()
        if args.workdir
        else Path(tempfile.mkdtemp(prefix="amrstitch-mutations-"))
    )
    t_start = time.perf_counter()
    rows = []
    try:
        src = tmp / "native"
        sync_tree(NATIVE, src)
        build_dir = tmp / "build"
        pkg = src / "python"
        print(f"building the unmutated copy in {tmp} ...", flush=True)
        ok, log = build(src, build_dir, python, args.jobs)
        if not ok:
            print(log)
            return 2
        if not args.no_baseline:
            status, dt, tail = run_tests(pkg, python, args.timeout, args.pytest)
            print(f"unmutated: tests {status} in {dt:.0f} s", flush=True)
            if status != "pass":
                print(tail)
                return 2
        for m in chosen:
            path = src / "src" / "core" / m.file
            original = path.read_text()
            path.write_text(original.replace(m.old, m.new, 1))
            t0 = time.perf_counter()
            try:
                ok, log = build(src, build_dir, python, args.jobs)
                tb = time.perf_counter() - t0
                if not ok:
                    rows.append((m, "BUILD FAILED", tb, 0.0, log.strip().splitlines()[-3:]))
                else:
                    status, dt, tail = run_tests(pkg, python, args.timeout, args.pytest)
                    verdict = "survived" if status == "pass" else f"killed ({status})"
                    first = [ln for ln in tail.splitlines() if ln.startswith("FAILED")][:1]
                    rows.append((m, verdict, tb, dt, first))
            finally:
                path.write_text(original)
            r = rows[-1]
            print(f"{m.name:24s} {r[1]:16s} build {r[2]:4.0f} s  tests {r[3]:4.0f} s", flush=True)
        # Leave the copy unmutated and rebuilt, so --keep gives a usable build.
        build(src, build_dir, python, args.jobs)
    finally:
        if args.keep:
            print(f"kept {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    total = time.perf_counter() - t_start
    print()
    print(f"{'mutation':24s} {'result':16s} what")
    for m, verdict, _tb, _dt, first in rows:
        print(f"{m.name:24s} {verdict:16s} {m.what}")
        for ln in first:
            print(f"{'':41s}{ln}")
    bad = [r for r in rows if not r[1].startswith("killed")]
    print(f"\n{len(rows) - len(bad)} of {len(rows)} killed; {total / 60:.1f} min in all")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
