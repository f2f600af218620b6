// The trilinear map of a cell (core/trilinear.h) and its inverses (invert_trilinear,
// locate_in_cell, integrate.h's invert_cell_map), checked against closed forms.
#include <gtest/gtest.h>

#include <random>

#include "core/integrate.h"
#include "core/trilinear.h"
#include "test_util.h"

namespace amrstitch {
namespace {

using testing::affine_cell;
using testing::frustum_cell;
using testing::jittered_cell;
using testing::unit_corner;

// A general trilinear polynomial in the cube parameters: the interpolant must reproduce
// it exactly from its 8 corner values. Distinct coefficients per axis catch a mix-up of
// the axes' weights.
struct Trilinear {
    double c[8];  // 1, u, v, w, uv, uw, vw, uvw
    double operator()(const Vec3& t) const {
        const double u = t[0], v = t[1], w = t[2];
        return c[0] + c[1] * u + c[2] * v + c[3] * w + c[4] * u * v + c[5] * u * w + c[6] * v * w +
               c[7] * u * v * w;
    }
};

TEST(Trilinear, WeightsArePartitionOfUnityAndInterpolateCorners) {
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> d(0.0, 1.0);
    for (int i = 0; i < 100; ++i) {
        const auto w = trilinear_weights({d(rng), d(rng), d(rng)});
        double s = 0;
        for (double x : w) {
            EXPECT_GE(x, 0.0);
            s += x;
        }
        EXPECT_NEAR(s, 1.0, 1e-15);
    }
    for (int c = 0; c < 8; ++c) {
        const auto w = trilinear_weights(unit_corner(c));
        for (int k = 0; k < 8; ++k) EXPECT_EQ(w[k], k == c ? 1.0 : 0.0) << c << " " << k;
    }
}

TEST(Trilinear, BothInterpolantsReproduceTrilinearPolynomials) {
    std::mt19937_64 rng(2);
    std::uniform_real_distribution<double> d(0.0, 1.0), coef(-5.0, 5.0);
    for (int rep = 0; rep < 20; ++rep) {
        Trilinear f;
        for (double& c : f.c) c = coef(rng);
        std::array<double, 8> v;
        for (int c = 0; c < 8; ++c) v[c] = f(unit_corner(c));
        for (int i = 0; i < 50; ++i) {
            const Vec3 t{d(rng), d(rng), d(rng)};
            EXPECT_NEAR(trilinear_value(v, t), f(t), 1e-13);
            EXPECT_NEAR(trilinear(v.data(), t[0], t[1], t[2]), f(t), 1e-13);
        }
    }
}

TEST(Trilinear, PositionOfAffineCellIsAffine) {
    const double a[3][3] = {{2.0, 0.3, -0.1}, {0.2, 1.5, 0.4}, {-0.3, 0.1, 0.8}};
    const Vec3 b{1.0, -2.0, 0.5};
    const auto p = affine_cell(a, b);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> d(0.0, 1.0);
    for (int i = 0; i < 50; ++i) {
        const Vec3 t{d(rng), d(rng), d(rng)};
        const Vec3 x = trilinear_position(p, t);
        for (int r = 0; r < 3; ++r) {
            EXPECT_NEAR(x[r], b[r] + a[r][0] * t[0] + a[r][1] * t[1] + a[r][2] * t[2], 1e-14);
        }
        // The Jacobian of an affine map is its matrix, everywhere.
        const Mat3 j = trilinear_jacobian(p, t);
        for (int col = 0; col < 3; ++col)
            for (int r = 0; r < 3; ++r) EXPECT_NEAR(j.col[col][r], a[r][col], 1e-14);
    }
}

TEST(Trilinear, JacobianMatchesFiniteDifferences) {
    std::mt19937_64 rng(4);
    std::uniform_real_distribution<double> d(0.1, 0.9);
    const double h = 1e-6;
    for (int rep = 0; rep < 10; ++rep) {
        const auto p = jittered_cell(rng, 0.2);
        const Vec3 t{d(rng), d(rng), d(rng)};
        const Mat3 j = trilinear_jacobian(p, t);
        for (int a = 0; a < 3; ++a) {
            Vec3 tp = t, tm = t;
            tp[a] += h;
            tm[a] -= h;
            const Vec3 xp = trilinear_position(p, tp), xm = trilinear_position(p, tm);
            for (int r = 0; r < 3; ++r) EXPECT_NEAR(j.col[a][r], (xp[r] - xm[r]) / (2 * h), 1e-8);
        }
        EXPECT_GT(j.det(), 0.0);  // a mildly jittered cube is not inverted
    }
}

TEST(Trilinear, InvertTrilinearRoundTripsOnDeformedCells) {
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> d(0.0, 1.0);
    for (int rep = 0; rep < 20; ++rep) {
        const auto p = jittered_cell(rng, 0.2);
        for (int i = 0; i < 20; ++i) {
            const Vec3 t{d(rng), d(rng), d(rng)};
            const Vec3 x = trilinear_position(p, t);
            Vec3 s{0.5, 0.5, 0.5};
            ASSERT_TRUE(invert_trilinear(p, x, s));
            for (int a = 0; a < 3; ++a) EXPECT_NEAR(s[a], t[a], 1e-10);
        }
    }
}

TEST(Trilinear, InvertTrilinearFailsOnAPointCell) {
    std::array<Vec3, 8> p;
    p.fill({1.0, 2.0, 3.0});
    Vec3 s{0.5, 0.5, 0.5};
    EXPECT_FALSE(invert_trilinear(p, {1.0, 2.0, 3.0}, s));
}

TEST(Trilinear, LocateInCellInsideOutsideAndCollapsed) {
    const auto p = frustum_cell();
    std::mt19937_64 rng(6);
    std::uniform_real_distribution<double> d(0.02, 0.98);
    for (int i = 0; i < 50; ++i) {
        const Vec3 t{d(rng), d(rng), d(rng)};
        Vec3 s;
        ASSERT_TRUE(locate_in_cell(p, trilinear_position(p, t), s));
        for (int a = 0; a < 3; ++a) EXPECT_NEAR(s[a], t[a], 1e-9);
        // Parameters beyond a face: outside, though maybe inside the bounding box.
        Vec3 out = t;
        out[i % 3] = (i & 1) ? 1.05 : -0.05;
        EXPECT_FALSE(locate_in_cell(p, trilinear_position(p, out), s)) << i;
    }
    // A pyramid: the 4 top corners collapsed onto one apex (a stitch cell shape).
    std::array<Vec3, 8> pyr;
    for (int c = 0; c < 8; ++c)
        pyr[c] = c < 4 ? Vec3{unit_corner(c)[0], unit_corner(c)[1], 0} : Vec3{0.5, 0.5, 1};
    for (int i = 0; i < 50; ++i) {
        const Vec3 t{d(rng), d(rng), d(rng)};
        const Vec3 x = trilinear_position(pyr, t);
        Vec3 s;
        ASSERT_TRUE(locate_in_cell(pyr, x, s));
        const Vec3 back = trilinear_position(pyr, s);
        for (int a = 0; a < 3; ++a) EXPECT_NEAR(back[a], x[a], 1e-9);
    }
    Vec3 s;
    EXPECT_FALSE(locate_in_cell(pyr, {0.05, 0.05, 0.9}, s));  // beside the apex
}

TEST(InvertCellMap, RecoversParametersFromACoarseGuess) {
    // The renderer's Exact mapping starts Newton from the linearly interpolated
    // parameters; a deformed cell puts that guess well off, and 12 iterations must
    // still reach the parameters to rounding.
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> d(0.0, 1.0), off(-0.15, 0.15);
    const auto fr = frustum_cell();
    for (int rep = 0; rep < 20; ++rep) {
        const auto p = rep % 2 ? fr : jittered_cell(rng, 0.2);
        for (int i = 0; i < 20; ++i) {
            const Vec3 t{d(rng), d(rng), d(rng)};
            const Vec3 x = trilinear_position(p, t);
            Vec3 guess;
            for (int a = 0; a < 3; ++a) guess[a] = std::min(1.0, std::max(0.0, t[a] + off(rng)));
            const Vec3 s = invert_cell_map(p.data(), x, guess);
            for (int a = 0; a < 3; ++a) EXPECT_NEAR(s[a], t[a], 1e-12) << rep << " " << i;
        }
    }
}

TEST(InvertCellMap, ExactInOneStepOnAffineCells) {
    const double a[3][3] = {{1.2, 0.4, 0.0}, {0.0, 0.9, -0.3}, {0.1, 0.0, 1.1}};
    const auto p = affine_cell(a, {0.5, 0.5, 0.5});
    const Vec3 t{0.3, 0.8, 0.45};
    const Vec3 s = invert_cell_map(p.data(), trilinear_position(p, t), {0.5, 0.5, 0.5});
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(s[k], t[k], 1e-14);
}

TEST(InvertCellMap, ClampsPointsOutsideTheCellToItsParameterCube) {
    const auto p = frustum_cell();
    const Vec3 s = invert_cell_map(p.data(), {-3.0, 0.5, 5.0}, {0.5, 0.5, 0.5});
    for (int a = 0; a < 3; ++a) {
        EXPECT_GE(s[a], 0.0);
        EXPECT_LE(s[a], 1.0);
    }
    EXPECT_EQ(s[0], 0.0);
    EXPECT_EQ(s[2], 1.0);
}

}  // namespace
}  // namespace amrstitch
