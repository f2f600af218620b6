// The region march (core/region_march.h) crosses a group of transparent cubes in one
// step. Its group bits must say exactly "every cube of the group is transparent" (checked
// against the cube bits), and skipping must leave each ray's result and crossing counts
// as the cube-by-cube march gives them (the march with group bits detached).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "core/mesh.h"
#include "core/region_march.h"
#include "core/render_settings.h"
#include "core/transfer_function.h"
#include "test_util.h"

namespace amrstitch {
namespace {

// One level of n^3 cells of size 1; the value is 2 near the centre and falls off with
// the distance, so the transfer function below leaves an opaque ball in transparent
// space (whole groups are transparent, others mixed).
std::shared_ptr<const Hierarchy> ball(int64_t n) {
    HierarchyInfo info;
    info.source = "<ball>";
    const IndexBox box{{0, 0, 0}, {n - 1, n - 1, n - 1}};
    HierarchyBuilder b({0, 0, 0}, {1, 1, 1}, {}, box, info);
    std::vector<double> v;
    const double c = 0.5 * static_cast<double>(n);
    for (int64_t k = 0; k < n; ++k)
        for (int64_t j = 0; j < n; ++j)
            for (int64_t i = 0; i < n; ++i) {
                const double x = i + 0.5 - c, y = j + 0.5 - c, z = k + 0.5 - c;
                v.push_back(2.0 - std::sqrt(x * x + y * y + z * z) / c * 2.0);
            }
    b.add_box(0, box, v.data(), {1, n, n * n});
    return b.finish();
}

// Opaque above 1.2 only.
TransferFunction ball_tf() {
    return TransferFunction({{0.1, 0.2, 0.9, 0.0}, {0.9, 0.5, 0.1, 0.0}, {1.0, 0.9, 0.2, 0.6}}, 0.0,
                            1.8, false);
}

struct Fixture {
    std::shared_ptr<const Hierarchy> h = ball(27);  // 26 cubes per axis: partial groups too
    Mesh mesh{h, -1};
    TransferFunction tf = ball_tf();
    RegionMarch R;
    Shading sh;
    std::vector<uint64_t> bits;
    Fixture() {
        const RegularRegion& r = mesh.regular_regions().at(0);
        R = region_march(*h, r);
        sh = shading_for(tf, RenderSettings{}, 0);
        transparent_cubes(R, sh, bits);
        attach_transparency(R, bits);
    }
};

TEST(RegionMarch, GroupBitsSayEveryCubeOfTheGroupIsTransparent) {
    Fixture f;
    const RegionMarch& R = f.R;
    const IndexBox cubes{R.clo, R.chi};
    ASSERT_EQ(f.bits.size(), transparency_words(cubes));
    const auto bit = [](const uint64_t* b, int64_t n) { return (b[n >> 6] >> (n & 63) & 1) != 0; };
    int64_t clear_groups = 0, mixed_groups = 0;
    for (int64_t gk = 0; gk * kGroup < cubes.extent(2); ++gk)
        for (int64_t gj = 0; gj * kGroup < cubes.extent(1); ++gj)
            for (int64_t gi = 0; gi * kGroup < cubes.extent(0); ++gi) {
                bool all = true, any = false;
                for (int64_t k = gk * kGroup; k < std::min((gk + 1) * kGroup, cubes.extent(2)); ++k)
                    for (int64_t j = gj * kGroup; j < std::min((gj + 1) * kGroup, cubes.extent(1));
                         ++j)
                        for (int64_t i = gi * kGroup;
                             i < std::min((gi + 1) * kGroup, cubes.extent(0)); ++i) {
                            const bool c = bit(R.clear, i + R.cstride[1] * j + R.cstride[2] * k);
                            all = all && c;
                            any = any || c;
                        }
                const int64_t g = gi + R.gstride[1] * gj + R.gstride[2] * gk;
                EXPECT_EQ(bit(R.group_clear, g), all) << gi << " " << gj << " " << gk;
                clear_groups += all;
                mixed_groups += any && !all;
            }
    // The case has both kinds, so the march below skips some groups and not others.
    EXPECT_GT(clear_groups, 20);
    EXPECT_GT(mixed_groups, 20);
}

// Marches [a, b] of the ray with and without the group bits.
void expect_same_march(const Fixture& f, const Ray& ray, bool exact_counts) {
    const RegionMarch& R = f.R;
    const Vec3 lo{R.coord(0, R.clo[0]), R.coord(1, R.clo[1]), R.coord(2, R.clo[2])};
    const Vec3 hi{R.coord(0, R.chi[0] + 1), R.coord(1, R.chi[1] + 1), R.coord(2, R.chi[2] + 1)};
    double a, b;
    if (!slab(ray, lo, hi, a, b) || !(a < b)) return;
    RegionMarch plain = R;
    plain.group_clear = nullptr;
    Accum skip, step;
    Crossings cs, cp;
    march_region(ray, a, b, R, f.sh, skip, cs);
    march_region(ray, a, b, plain, f.sh, step, cp);
    EXPECT_EQ(skip.T, step.T);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(skip.E[k], step.E[k]);
    EXPECT_EQ(cs.shaded, cp.shaded);
    if (exact_counts) {
        EXPECT_EQ(cs.all, cp.all);
    }
}

TEST(RegionMarch, SkippingGroupsChangesNoRayAndNoCount) {
    Fixture f;
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> in(0.5, 26.5), out(-20.0, 47.0);
    int opaque = 0;
    for (int n = 0; n < 4000; ++n) {
        Vec3 from{out(rng), out(rng), out(rng)};
        from[n % 3] = n % 2 ? -15.0 : 42.0;  // outside the box
        const Vec3 to{in(rng), in(rng), in(rng)};
        Ray ray = testing::ray_through(from, to);
        if (n % 4 == 1) {
            // A ray range that starts or ends inside the box.
            ray.cut0 = 10.0 + in(rng);
            ray.cut1 = ray.cut0 + in(rng);
        }
        expect_same_march(f, ray, true);
        Accum acc;
        Crossings c;
        march_region(ray, 0, 200, f.R, f.sh, acc, c);
        opaque += acc.T < 1.0;
    }
    EXPECT_GT(opaque, 400);  // many rays meet the ball, many do not
    EXPECT_LT(opaque, 3600);
}

TEST(RegionMarch, SkippingGroupsOnAxisAndLatticeDiagonalRays) {
    // Rays along an axis (two direction components 0) and through lattice points
    // diagonally, where planes of two or three axes are crossed at the same t. The march
    // counts such simultaneous planes as one cube, the skip as one per plane, so only the
    // result and the shaded count are compared there.
    Fixture f;
    for (int i = 0; i < 26; ++i) {
        for (int j = 0; j < 26; j += 5) {
            expect_same_march(f, testing::make_ray({i + 0.7, j + 0.3, -5.0}, {0, 0, 1}), true);
            expect_same_march(f, testing::make_ray({-5.0, i + 0.2, j + 0.9}, {1, 0, 0}), true);
            const Vec3 p{0.5 + i, 0.5 + j, 0.5};
            expect_same_march(f, testing::ray_through({p[0] - 9, p[1] - 9, p[2] - 9}, p), false);
            expect_same_march(f, testing::ray_through({p[0] + 9, p[1] - 9, p[2] - 9}, p), false);
        }
    }
}

}  // namespace
}  // namespace amrstitch
