// Ray against cell geometry (core/ray_cell.h): the slab test, lattice boxes, general
// cells, and the exact edge predicates that make shared faces watertight.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <vector>

#include "core/hierarchy.h"
#include "core/ray_cell.h"
#include "core/trilinear.h"
#include "test_util.h"

namespace amrstitch {
namespace {

using testing::affine_cell;
using testing::at;
using testing::distance;
using testing::frustum_cell;
using testing::jittered_cell;
using testing::make_ray;
using testing::ray_through;

// ---------------------------------------------------------------- slab

TEST(Slab, AxisRayEntersAndLeavesAtTheFacePlanes) {
    const Ray r = make_ray({-1.0, 0.25, 0.5}, {1.0, 0.0, 0.0});
    double t0, t1;
    ASSERT_TRUE(slab(r, {0, 0, 0}, {1, 1, 1}, t0, t1));
    EXPECT_EQ(t0, 1.0);
    EXPECT_EQ(t1, 2.0);
}

TEST(Slab, DiagonalRay) {
    const Ray r = make_ray({-1.0, -1.0, -1.0}, {1.0, 1.0, 1.0});
    double t0, t1;
    ASSERT_TRUE(slab(r, {0, 0, 0}, {1, 1, 1}, t0, t1));
    EXPECT_NEAR(t0, std::sqrt(3.0), 1e-15);
    EXPECT_NEAR(t1, 2 * std::sqrt(3.0), 1e-15);
}

TEST(Slab, RayParallelToFacesIsInsideOnTheLowerPlaneOnly) {
    double t0, t1;
    // Half-open [lo, hi): on the lower plane inside, on the upper plane outside, so two
    // boxes sharing a plane never both claim a ray running in it.
    EXPECT_TRUE(slab(make_ray({0.5, 0.0, -1.0}, {0, 0, 1}), {0, 0, 0}, {1, 1, 1}, t0, t1));
    EXPECT_EQ(t0, 1.0);
    EXPECT_EQ(t1, 2.0);
    EXPECT_FALSE(slab(make_ray({0.5, 1.0, -1.0}, {0, 0, 1}), {0, 0, 0}, {1, 1, 1}, t0, t1));
    EXPECT_FALSE(slab(make_ray({1.5, 0.5, -1.0}, {0, 0, 1}), {0, 0, 0}, {1, 1, 1}, t0, t1));
}

TEST(Slab, MissingRayGivesAnEmptyInterval) {
    const Ray r = make_ray({-1.0, 2.0, 0.5}, {1.0, 0.1, 0.0});
    double t0, t1;
    ASSERT_TRUE(slab(r, {0, 0, 0}, {1, 1, 1}, t0, t1));
    EXPECT_GT(t0, t1);
}

// ---------------------------------------------------------------- lattice boxes

// One level, cells of size 1 from the origin: lattice point i sits at i + 0.5.
std::shared_ptr<Hierarchy> unit_lattice(int64_t n) {
    HierarchyBuilder b({0, 0, 0}, {1, 1, 1}, {}, IndexBox{{0, 0, 0}, {n - 1, n - 1, n - 1}},
                       HierarchyInfo{});
    const std::vector<double> v(static_cast<size_t>(n * n * n), 1.0);
    b.add_box(0, IndexBox{{0, 0, 0}, {n - 1, n - 1, n - 1}}, v.data(), {1, n, n * n});
    return b.finish();
}

TEST(LatticeBox, CornersAreCellCentres) {
    const auto h = unit_lattice(16);
    const LatticeBox b = lattice_box(*h, 0, {2, 3, 4}, {9, 8, 12});
    EXPECT_EQ(b.wlo, (Vec3{2.5, 3.5, 4.5}));
    EXPECT_EQ(b.whi, (Vec3{9.5, 8.5, 12.5}));
}

TEST(LatticeBox, AgreesWithSlabAndExactVersionOnGenericRays) {
    const auto h = unit_lattice(16);
    const LatticeBox b = lattice_box(*h, 0, {2, 3, 4}, {9, 8, 12});
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> out(-20.0, 36.0), in(0.0, 1.0);
    int hits = 0, misses = 0;
    for (int i = 0; i < 2000; ++i) {
        const Vec3 o{out(rng), out(rng), out(rng)};
        // Half the rays aim into the box, half anywhere.
        Vec3 target;
        for (int a = 0; a < 3; ++a) {
            target[a] = i % 2 ? b.wlo[a] + in(rng) * (b.whi[a] - b.wlo[a]) : out(rng);
        }
        const Ray r = ray_through(o, target);
        double s0, s1, f0, f1, e0, e1;
        ASSERT_TRUE(slab(r, b.wlo, b.whi, s0, s1));
        const bool fast = lattice_box_interval(r, b, f0, f1);
        const bool exact = lattice_box_interval_exact(r, b, e0, e1);
        ASSERT_EQ(fast, exact) << i;
        if (s1 - s0 > 1e-6) {
            ASSERT_TRUE(fast) << i;
            EXPECT_EQ(f0, s0);
            EXPECT_EQ(f1, s1);
            ++hits;
        } else if (s0 - s1 > 1e-6) {
            EXPECT_FALSE(fast) << i;
            ++misses;
        }
        if (fast) {
            EXPECT_EQ(f0, e0);
            EXPECT_EQ(f1, e1);
        }
    }
    EXPECT_GT(hits, 900);  // the sample really exercises both outcomes
    EXPECT_GT(misses, 300);
}

struct Interval {
    double t0, t1;
};

// Do the intervals chain from `start` to `stop`, each beginning exactly (bit for bit)
// where another ends? As the renderer's check counts it: every t value is entered as
// often as it is left, except the first start and the last end (zero-length and
// inverted links, from rays through an edge, are allowed).
bool chains(const std::vector<Interval>& parts, double start, double stop) {
    std::map<double, int> balance;  // starts minus ends at each t
    for (const Interval& p : parts) {
        ++balance[p.t0];
        --balance[p.t1];
    }
    --balance[start];
    ++balance[stop];
    for (const auto& [t, b] : balance) {
        if (b != 0) return false;
    }
    return !parts.empty();
}

// The 2 x 2 x 2 boxes tiling lattice points 2..14, split at lattice point 8 (the plane
// 8.5) in each axis. Rays through their shared corner, edges and faces must pass from
// box to box without a gap or an overlap: the entry of the next box is bit for bit the
// exit of the last, also where rounding makes three planes nearly tie.
TEST(LatticeBox, BoxesSharingCornersAndEdgesChainExactly) {
    const auto h = unit_lattice(16);
    const LatticeBox whole = lattice_box(*h, 0, {2, 2, 2}, {14, 14, 14});
    std::vector<LatticeBox> parts;
    for (int c = 0; c < 8; ++c) {
        Index3 lo, hi;
        for (int a = 0; a < 3; ++a) {
            lo[a] = (c >> a & 1) ? 8 : 2;
            hi[a] = (c >> a & 1) ? 14 : 8;
        }
        parts.push_back(lattice_box(*h, 0, lo, hi));
    }
    std::mt19937_64 rng(12);
    std::uniform_real_distribution<double> out(-30.0, 40.0), face(2.5, 14.5);
    int tested = 0;
    for (int i = 0; i < 3000; ++i) {
        Vec3 target{8.5, 8.5, 8.5};                 // the shared corner
        if (i % 3 == 1) target[i % 2] = face(rng);  // a shared edge
        if (i % 3 == 2) {                           // a shared face
            target[0] = face(rng);
            target[1] = face(rng);
        }
        Vec3 o{out(rng), out(rng), out(rng)};
        if (i % 50 == 0) {  // parallel to two axes, in two of the splitting planes
            o = {8.5, 8.5, -5.0};
            target = {8.5, 8.5, 20.0};
        }
        const Ray r = ray_through(o, target);
        double w0, w1;
        if (!lattice_box_interval(r, whole, w0, w1) || !(w1 - w0 > 1e-6)) continue;
        std::vector<Interval> got;
        for (const LatticeBox& b : parts) {
            double t0, t1;
            if (lattice_box_interval(r, b, t0, t1)) got.push_back({t0, t1});
        }
        std::ostringstream parts_text;
        parts_text.precision(17);
        for (const Interval& p : got) parts_text << " [" << p.t0 << ", " << p.t1 << "]";
        ASSERT_TRUE(chains(got, w0, w1))
            << "ray " << i << " through (" << target[0] << ", " << target[1] << ", " << target[2]
            << "): whole [" << w0 << ", " << w1 << "], parts" << parts_text.str();
        ++tested;
    }
    EXPECT_GT(tested, 2000);
}

// ---------------------------------------------------------------- general cells

struct Cell {
    std::array<Vec3, 8> pos;
    std::array<uint32_t, 8> id;
    CellGeometry geometry() const { return {pos.data(), id.data()}; }
};

Cell with_ids(const std::array<Vec3, 8>& pos,
              std::array<uint32_t, 8> id = {0, 1, 2, 3, 4, 5, 6, 7}) {
    return {pos, id};
}

int hit_cell(const Ray& r, const Cell& c, CellHit* out) {
    const CellGeometry g = c.geometry();
    return intersect_cell(r, g, triangulate_cell(g), out);
}

TEST(IntersectCell, AxisAlignedCubeMatchesSlabBitForBit) {
    const Cell cube = with_ids(affine_cell({{2.0, 0, 0}, {0, 1.0, 0}, {0, 0, 0.5}}, {1, 2, 3}));
    std::mt19937_64 rng(21);
    std::uniform_real_distribution<double> out(-5.0, 8.0), in(0.05, 0.95);
    for (int i = 0; i < 500; ++i) {
        const Vec3 target{1 + 2 * in(rng), 2 + in(rng), 3 + 0.5 * in(rng)};
        const Ray r = ray_through({out(rng), out(rng), out(rng)}, target);
        CellHit hit[6];
        ASSERT_EQ(hit_cell(r, cube, hit), 1) << i;
        double t0, t1;
        slab(r, {1, 2, 3}, {3, 3, 3.5}, t0, t1);
        EXPECT_EQ(hit[0].t0, t0);
        EXPECT_EQ(hit[0].t1, t1);
        const Vec3 p0 = at(r, t0), p1 = at(r, t1);
        const Vec3 lo{1, 2, 3}, size{2, 1, 0.5};
        for (int a = 0; a < 3; ++a) {
            EXPECT_NEAR(hit[0].s0[a], (p0[a] - lo[a]) / size[a], 1e-12);
            EXPECT_NEAR(hit[0].s1[a], (p1[a] - lo[a]) / size[a], 1e-12);
        }
    }
}

TEST(IntersectCell, AffineCellHitParametersMapToTheHitPoints) {
    const Cell cell =
        with_ids(affine_cell({{1.0, 0.5, 0}, {0.2, 1.0, 0.3}, {0, -0.2, 1.2}}, {0, 0, 0}));
    std::mt19937_64 rng(22);
    std::uniform_real_distribution<double> out(-6.0, 6.0), in(0.05, 0.95);
    for (int i = 0; i < 500; ++i) {
        const Vec3 target = trilinear_position(cell.pos, {in(rng), in(rng), in(rng)});
        const Ray r = ray_through({out(rng), out(rng), out(rng)}, target);
        CellHit hit[6];
        ASSERT_EQ(hit_cell(r, cell, hit), 1) << i;
        EXPECT_LT(hit[0].t0, hit[0].t1);
        EXPECT_LT(distance(trilinear_position(cell.pos, hit[0].s0), at(r, hit[0].t0)), 1e-12);
        EXPECT_LT(distance(trilinear_position(cell.pos, hit[0].s1), at(r, hit[0].t1)), 1e-12);
        Vec3 s;
        EXPECT_TRUE(locate_in_cell(cell.pos, at(r, 0.5 * (hit[0].t0 + hit[0].t1)), s));
    }
}

TEST(IntersectCell, RaysMissingTheCellGiveNoHit) {
    const Cell cell = with_ids(frustum_cell());
    std::mt19937_64 rng(23);
    std::uniform_real_distribution<double> d(-1.0, 1.0);
    CellHit hit[6];
    for (int i = 0; i < 200; ++i) {
        // t is not clipped, so a miss must miss along the whole line: keep y beyond 1.
        const Ray r = make_ray({3.0 * d(rng), 5.5 + d(rng), d(rng)}, {0.2 * d(rng), 0.0, 1.0});
        EXPECT_EQ(hit_cell(r, cell, hit), 0) << i;
    }
    // Inside the bounding box, outside the slanted face x = 0.2 z / 1.5 (at z = 1.4 the
    // cell starts at x = 0.187).
    EXPECT_EQ(hit_cell(make_ray({0.05, -5.0, 1.4}, {0, 1, 0}), cell, hit), 0);
    EXPECT_EQ(hit_cell(make_ray({0.25, -5.0, 1.4}, {0, 1, 0}), cell, hit), 1);
}

TEST(IntersectCell, FrustumEntryAndExitAreOnTheBoundary) {
    const Cell cell = with_ids(frustum_cell());
    std::mt19937_64 rng(24);
    std::uniform_real_distribution<double> out(-6.0, 6.0), in(0.1, 0.9);
    for (int i = 0; i < 300; ++i) {
        const Vec3 target = trilinear_position(cell.pos, {in(rng), in(rng), in(rng)});
        const Ray r = ray_through({out(rng), out(rng), out(rng)}, target);
        CellHit hit[6];
        ASSERT_EQ(hit_cell(r, cell, hit), 1) << i;
        const double t0 = hit[0].t0, t1 = hit[0].t1, eps = 1e-7 * (t1 - t0);
        Vec3 s;
        EXPECT_FALSE(locate_in_cell(cell.pos, at(r, t0 - eps), s, 0.0));
        EXPECT_TRUE(locate_in_cell(cell.pos, at(r, t0 + eps), s, 0.0));
        EXPECT_TRUE(locate_in_cell(cell.pos, at(r, t1 - eps), s, 0.0));
        EXPECT_FALSE(locate_in_cell(cell.pos, at(r, t1 + eps), s, 0.0));
    }
}

// Two jittered hexahedra sharing a bilinear (non-planar) face, with the same vertex ids
// on it as the mesh gives them. Every ray crossing the face leaves the first cell
// exactly where it enters the second, with the same face parameters, also rays through
// the edge between the face's two triangles, where the exact predicate decides. (Rays
// through the face's own edges and corners leave through other cells' faces, which
// this pair does not have.)
TEST(IntersectCell, NeighboursSharingAFaceAgreeBitForBit) {
    std::mt19937_64 rng(25);
    std::uniform_real_distribution<double> jit(-0.15, 0.15), u(0.0, 1.0), out(-4.0, 4.0);
    int crossings = 0;
    for (int rep = 0; rep < 20; ++rep) {
        // A 3 x 2 x 2 grid of points, id = i + 3 * (j + 2 * k).
        Vec3 grid[12];
        for (int k = 0; k < 2; ++k)
            for (int j = 0; j < 2; ++j)
                for (int i = 0; i < 3; ++i) {
                    grid[i + 3 * (j + 2 * k)] = {i + jit(rng), j + jit(rng), k + jit(rng)};
                }
        Cell cells[2];
        for (int side = 0; side < 2; ++side) {
            for (int c = 0; c < 8; ++c) {
                const int id = (side + (c & 1)) + 3 * (((c >> 1) & 1) + 2 * ((c >> 2) & 1));
                cells[side].pos[c] = grid[id];
                cells[side].id[c] = static_cast<uint32_t>(id);
            }
        }
        for (int i = 0; i < 200; ++i) {
            // A point of the shared face (cell 0's u = 1 face), or of one of the face's
            // two diagonals (straight segments between its corners: one of them is the
            // triangles' common edge).
            Vec3 target =
                trilinear_position(cells[0].pos, {1.0, 0.05 + 0.9 * u(rng), 0.05 + 0.9 * u(rng)});
            if (i % 2 == 1) {
                const int a = i % 4 == 1 ? 1 : 3, b = i % 4 == 1 ? 7 : 5;  // corner pairs
                const double f = 0.05 + 0.9 * u(rng);
                for (int k = 0; k < 3; ++k) {
                    target[k] = cells[0].pos[a][k] + f * (cells[0].pos[b][k] - cells[0].pos[a][k]);
                }
            }
            const Vec3 o{-3.0, target[1] + out(rng), target[2] + out(rng)};
            const Ray r = ray_through(o, target);
            CellHit a[6], b[6];
            const int na = hit_cell(r, cells[0], a), nb = hit_cell(r, cells[1], b);
            // The hit of cell 0 that ends on the shared face and that of cell 1 starting
            // there: those whose parameter u is 1 and 0 (to rounding: barycentric sums).
            const CellHit* exit = nullptr;
            const CellHit* entry = nullptr;
            for (int k = 0; k < na; ++k) {
                if (std::fabs(a[k].s1[0] - 1.0) < 1e-9) exit = &a[k];
            }
            for (int k = 0; k < nb; ++k) {
                if (std::fabs(b[k].s0[0]) < 1e-9) entry = &b[k];
            }
            ASSERT_TRUE(exit && entry) << rep << " " << i;
            EXPECT_EQ(exit->t1, entry->t0) << rep << " " << i;
            EXPECT_EQ(exit->s1[1], entry->s0[1]);
            EXPECT_EQ(exit->s1[2], entry->s0[2]);
            ++crossings;
        }
    }
    EXPECT_GT(crossings, 3000);
}

// ---------------------------------------------------------------- exact predicates

__extension__ typedef __int128 Int128;

// Two stitch cells of a ratio-4 layout (frame units, vertex ids as the mesh numbers
// them) sharing the bilinear face P Q G R, whose edge P R runs nearly along the ray and
// whose edge R G the ray meets. The patch's only crossing is at that edge; its two
// triangles put a crossing 1.3 cells further on, where the patch is not (the first
// exact-face renderer took that t: cell 710 got a 3.2-long segment, 709 an inverted
// one). The truth comes from an independent Newton solve of ray against patch.
TEST(IntersectCell, ExactFacesPlaceAnEdgeCrossingOnThePatch) {
    const Vec3 P{18, 6, 10}, Q{18, 10, 10}, R{18, 6, 14};
    const Vec3 F{16.5, 8.5, 12.5}, G{17.5, 8.5, 12.5}, H{18.5, 8.5, 12.5};
    const Cell c709 =
        with_ids({P, P, Q, Q, R, R, F, G}, {140, 140, 148, 148, 204, 204, 1664, 1665});
    const Cell c710 =
        with_ids({P, P, Q, Q, R, R, G, H}, {140, 140, 148, 148, 204, 204, 1665, 1666});
    const Ray r =
        make_ray({16, 16, 100}, {0.021309024052432912, -0.10654512026216445, -0.99407950529233524});
    auto length = [&](const Cell& c) {
        const CellGeometry g = c.geometry();
        CellHit hits[6];
        const int n = intersect_cell(r, g, triangulate_cell(g, true), hits);
        double len = 0;
        for (int k = 0; k < n; ++k) {
            EXPECT_GT(hits[k].t1 - hits[k].t0, -1e-9);
            len += std::max(0.0, hits[k].t1 - hits[k].t0);
        }
        return len;
    };
    EXPECT_NEAR(length(c709), 88.854876350 - 86.955981145, 1e-8);
    EXPECT_NEAR(length(c710), 0.0, 1e-8);
}

// Exact sign of a.x * b.y - a.y * b.x for integer coordinates below 2^52.
int exact_cross_sign(int64_t ax, int64_t ay, int64_t bx, int64_t by) {
    const Int128 d = static_cast<Int128>(ax) * by - static_cast<Int128>(ay) * bx;
    return d > 0 ? 1 : (d < 0 ? -1 : 0);
}

TEST(Cross2, SignIsExactForNearlyCollinearPoints) {
    std::mt19937_64 rng(31);
    std::uniform_int_distribution<int64_t> big(-(int64_t{1} << 50), int64_t{1} << 50);
    std::uniform_int_distribution<int64_t> tiny(-3, 3);
    int decided_by_rounding = 0;
    for (int i = 0; i < 20000; ++i) {
        const int64_t ax = big(rng), ay = big(rng);
        // b = a scaled by a simple ratio, nudged by a few units: the true cross product
        // is tiny against the products, where plain double arithmetic gets its sign wrong.
        const int64_t bx = ax / 2 * 3 + tiny(rng), by = ay / 2 * 3 + tiny(rng);
        const Sheared a{static_cast<double>(ax), static_cast<double>(ay), 0};
        const Sheared b{static_cast<double>(bx), static_cast<double>(by), 0};
        const double v = cross2(a, b);
        const int want = exact_cross_sign(ax, ay, bx, by);
        ASSERT_EQ((v > 0) - (v < 0), want) << ax << " " << ay << " " << bx << " " << by;
        const double naive = a.x * b.y - a.y * b.x;
        if ((naive > 0) - (naive < 0) != want) ++decided_by_rounding;
    }
    EXPECT_GT(decided_by_rounding, 100);  // the naive formula would have failed these
}

TEST(EdgeSign, AntisymmetricAndNeverZeroForDistinctPoints) {
    std::mt19937_64 rng(32);
    std::uniform_int_distribution<int> small(-3, 3);
    for (int i = 0; i < 5000; ++i) {
        // Small integer points: many are collinear with the ray (the origin), where the
        // symbolic perturbation decides.
        const Sheared a{static_cast<double>(small(rng)), static_cast<double>(small(rng)), 0};
        const Sheared b{static_cast<double>(small(rng)), static_cast<double>(small(rng)), 0};
        double vab, vba;
        const int sab = edge_sign(a, b, vab), sba = edge_sign(b, a, vba);
        if (a.x == b.x && a.y == b.y) {
            EXPECT_EQ(sab, 0);
            EXPECT_EQ(sba, 0);
            continue;
        }
        EXPECT_NE(sab, 0);
        EXPECT_EQ(sab, -sba);
        EXPECT_EQ(vab, -vba);
        if (vab != 0) {
            EXPECT_EQ(sab, vab > 0 ? 1 : -1);
        }
    }
}

TEST(EdgeSign, PerturbationMovesTheRayTowardsPositiveX) {
    // The ray (the origin) lies on the edge from (0, -1) to (0, 1); the tie is broken as
    // for a ray moved to (eps, eps^2), to the edge's right: negative.
    double v;
    EXPECT_EQ(edge_sign({0, -1, 0}, {0, 1, 0}, v), -1);
    EXPECT_EQ(v, 0.0);
    // On the edge from (-1, 0) to (1, 0) that ray lies above, to its left: positive.
    EXPECT_EQ(edge_sign({-1, 0, 0}, {1, 0, 0}, v), 1);
}

TEST(Ray, ShearFrameMapsTheRayToTheZAxis) {
    std::mt19937_64 rng(33);
    std::uniform_real_distribution<double> d(-1.0, 1.0);
    for (int i = 0; i < 200; ++i) {
        const Ray r = make_ray({d(rng), d(rng), d(rng)}, {d(rng), d(rng), d(rng)});
        EXPECT_NEAR(r.d[0] * r.d[0] + r.d[1] * r.d[1] + r.d[2] * r.d[2], 1.0, 1e-15);
        const double t = 3.0 * d(rng);
        const Sheared s = shear(r, at(r, t));
        EXPECT_NEAR(s.x, 0.0, 1e-14);
        EXPECT_NEAR(s.y, 0.0, 1e-14);
        EXPECT_NEAR(s.z, t, 1e-14);
    }
}

}  // namespace
}  // namespace amrstitch
