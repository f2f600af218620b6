// Camera::pixel_bounds: every pixel whose ray meets a cell lies in the bounds of the
// cell's corners (the renderer projects a cell only there), and the bounds hold no
// pixel whose centre lies outside the corners' projection (sub-pixel stitch cells are
// tested against the pixels they can cover, not against a margin around them).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <random>

#include "core/camera.h"
#include "core/ray_cell.h"
#include "test_util.h"

namespace amrstitch {
namespace {

using testing::jittered_cell;

constexpr int kWidth = 48, kHeight = 40;

// Perspective, orthographic, and perspective from matrices with a lens shift and a
// near clip plane (as Blender's cameras come).
std::array<Camera, 3> cameras() {
    const Camera look =
        Camera::look_at({3.0, -2.5, 2.0}, {0.5, 0.5, 0.5}, {0, 0, 1}, 20.0, kWidth, kHeight);
    const double f = 4.5, aspect = static_cast<double>(kWidth) / kHeight, n = 0.5, far = 50.0;
    const Mat4 shifted{{{f / aspect, 0.0, 0.21, 0.0},
                        {0.0, f, -0.13, 0.0},
                        {0.0, 0.0, (far + n) / (n - far), 2.0 * far * n / (n - far)},
                        {0.0, 0.0, -1.0, 0.0}}};
    return {
        look,
        Camera::orthographic({2.5, 2.0, -1.5}, {0.5, 0.5, 0.5}, {0, 0, 1}, 1.2, kWidth, kHeight),
        Camera::from_matrices(look.world_to_camera(), shifted, kWidth, kHeight)};
}

// A jittered cell scaled by `size` about a random point of the unit cube.
std::array<Vec3, 8> random_cell(std::mt19937_64& rng, double size) {
    std::uniform_real_distribution<double> u(0.1, 0.9);
    const Vec3 at{u(rng), u(rng), u(rng)};
    std::array<Vec3, 8> p = jittered_cell(rng, 0.2);
    for (Vec3& q : p) {
        for (int k = 0; k < 3; ++k) q[k] = at[k] + size * (q[k] - 0.5);
    }
    return p;
}

// Projected x and y range of the points.
void projected_range(const Camera& cam, const std::array<Vec3, 8>& p, double lo[2], double hi[2]) {
    lo[0] = lo[1] = INFINITY;
    hi[0] = hi[1] = -INFINITY;
    for (const Vec3& q : p) {
        const auto s = cam.project(q);
        for (int k = 0; k < 2; ++k) {
            lo[k] = std::min(lo[k], s[k]);
            hi[k] = std::max(hi[k], s[k]);
        }
    }
}

TEST(PixelBounds, HoldEveryPixelWhoseRayMeetsTheCell) {
    std::mt19937_64 rng(7);
    const uint32_t vertex[8] = {0, 1, 2, 3, 4, 5, 6, 7};
    for (const Camera& cam : cameras()) {
        int hits = 0;
        for (int n = 0; n < 300; ++n) {
            // From a tenth of a pixel to several pixels across.
            const double size = std::exp(std::uniform_real_distribution<double>(-5.0, -1.5)(rng));
            const std::array<Vec3, 8> p = random_cell(rng, size);
            int x0, y0, x1, y1;
            const bool seen = cam.pixel_bounds(p.data(), 8, x0, y0, x1, y1);
            const CellGeometry geo{p.data(), vertex};
            for (const bool exact : {false, true}) {
                const CellTriangles tris = triangulate_cell(geo, exact);
                for (int y = 0; y < kHeight; ++y) {
                    for (int x = 0; x < kWidth; ++x) {
                        CellHit out[6];
                        if (intersect_cell(cam.ray(x, y), geo, tris, out) == 0) continue;
                        ++hits;
                        ASSERT_TRUE(seen && x >= x0 && x <= x1 && y >= y0 && y <= y1)
                            << "cell " << n << " of size " << size << " met by pixel (" << x << ", "
                            << y << ") outside [" << x0 << ", " << x1 << "] x [" << y0 << ", " << y1
                            << "]";
                    }
                }
            }
        }
        EXPECT_GT(hits, 1000);  // the cells were on screen
    }
}

TEST(PixelBounds, HoldOnlyPixelsWhoseCentreIsInTheProjection) {
    std::mt19937_64 rng(11);
    int empty = 0;
    for (const Camera& cam : cameras()) {
        for (int n = 0; n < 500; ++n) {
            const double size = std::exp(std::uniform_real_distribution<double>(-5.0, -1.5)(rng));
            const std::array<Vec3, 8> p = random_cell(rng, size);
            double lo[2], hi[2];
            projected_range(cam, p, lo, hi);
            int b[2][2];
            const bool seen = cam.pixel_bounds(p.data(), 8, b[0][0], b[1][0], b[0][1], b[1][1]);
            // Per axis, the pixels whose centre i + 0.5 is surely inside [lo, hi] (a
            // ten-thousandth of a pixel in from either end) and those possibly inside.
            const int size_px[2] = {kWidth, kHeight};
            int sure[2][2], maybe[2][2];
            for (int k = 0; k < 2; ++k) {
                sure[k][0] = maybe[k][0] = size_px[k];
                sure[k][1] = maybe[k][1] = -1;
                for (int i = 0; i < size_px[k]; ++i) {
                    const double c = i + 0.5;
                    if (c > lo[k] + 1e-4 && c < hi[k] - 1e-4) {
                        sure[k][0] = std::min(sure[k][0], i);
                        sure[k][1] = std::max(sure[k][1], i);
                    }
                    if (c >= lo[k] - 1e-4 && c <= hi[k] + 1e-4) {
                        maybe[k][0] = std::min(maybe[k][0], i);
                        maybe[k][1] = std::max(maybe[k][1], i);
                    }
                }
            }
            const bool some_sure = sure[0][0] <= sure[0][1] && sure[1][0] <= sure[1][1];
            const bool some_maybe = maybe[0][0] <= maybe[0][1] && maybe[1][0] <= maybe[1][1];
            if (!some_maybe) {
                EXPECT_FALSE(seen) << "cell " << n << " covers no pixel centre";
            }
            if (some_sure) {
                ASSERT_TRUE(seen) << "cell " << n << " covers a pixel centre";
            }
            if (seen) {
                for (int k = 0; k < 2; ++k) {
                    EXPECT_LE(b[k][0], sure[k][0]) << "cell " << n << " axis " << k;
                    EXPECT_GE(b[k][1], sure[k][1]) << "cell " << n << " axis " << k;
                    EXPECT_GE(b[k][0], maybe[k][0]) << "cell " << n << " axis " << k;
                    EXPECT_LE(b[k][1], maybe[k][1]) << "cell " << n << " axis " << k;
                }
            } else {
                ++empty;
            }
        }
    }
    // Sub-pixel cells between pixel centres cover none of them.
    EXPECT_GT(empty, 50);
}

}  // namespace
}  // namespace amrstitch
