// The integration of one cell (core/integrate.h): integrate_box and integrate_cell
// against the analytic transparency of a linear field under a transfer function whose
// alpha is linear in the value, with the midpoint rule's error bound as tolerance, and
// the value at a single sample against the field itself.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "core/integrate.h"
#include "core/ray_cell.h"
#include "core/transfer_function.h"
#include "core/trilinear.h"
#include "test_util.h"

namespace amrstitch {
namespace {

using testing::affine_cell;
using testing::at;
using testing::frustum_cell;
using testing::ray_through;

constexpr double kColour[3] = {0.9, 0.5, 0.2};

// Constant colour; alpha from a0 at vmin to a1 at vmax, linear in between.
TransferFunction ramp(double vmin, double vmax, double a0, double a1, double unit = 1.0) {
    return TransferFunction(
        {{kColour[0], kColour[1], kColour[2], a0}, {kColour[0], kColour[1], kColour[2], a1}}, vmin,
        vmax, false, unit);
}

Shading shading(const TransferFunction& tf, int samples, Mapping mapping = Mapping::Linear) {
    Shading sh;
    sh.tf = &tf;
    sh.samples = samples;
    sh.mapping = mapping;
    sh.inv_unit = 1.0 / tf.unit();
    return sh;
}

// A field linear in world position.
struct Linear {
    double c0;
    Vec3 g;
    double operator()(const Vec3& x) const { return c0 + g[0] * x[0] + g[1] * x[1] + g[2] * x[2]; }
};

// The exact optical depth of [0, len] when alpha runs linearly from al0 to al1 over it:
// tau = -ln(1 - alpha), integrated in closed form, and the midpoint rule's error bound
// for n samples, len h^2 max|tau''| / 24 with tau'' = k^2 / (1 - alpha)^2.
struct Depth {
    double exact, bound;
};
Depth optical_depth(double al0, double al1, double len, int n) {
    const double k = (al1 - al0) / len;
    const double u0 = 1 - al0, u1 = 1 - al1;
    const double exact = std::fabs(k) < 1e-14
                             ? -len * std::log(u0)
                             : ((u1 * std::log(u1) - u1) - (u0 * std::log(u0) - u0)) / k;
    const double h = len / n, umin = std::min(u0, u1);
    return {exact, len * h * h * k * k / (umin * umin) / 24};
}

// The optical depth a result stands for.
double depth_of(const Accum& acc) { return -std::log(acc.T); }

struct BoxCase {
    Vec3 lo, size;
    std::array<double, 8> values;  // at the corners, corner c at lo + size * bits(c)
    Vec3 inv() const { return {1 / size[0], 1 / size[1], 1 / size[2]}; }
    Vec3 corner(int c) const {
        return {lo[0] + ((c & 1) ? size[0] : 0), lo[1] + ((c & 2) ? size[1] : 0),
                lo[2] + ((c & 4) ? size[2] : 0)};
    }
};

BoxCase linear_box(const Linear& f) {
    BoxCase b{{1.0, -0.5, 2.0}, {0.5, 0.8, 1.25}, {}};
    for (int c = 0; c < 8; ++c) b.values[c] = f(b.corner(c));
    return b;
}

// Distinct weights per axis, so any mix-up of the interpolation axes changes the samples.
const Linear kField{0.5, {0.3, 0.5, 0.7}};

TEST(IntegrateBox, ConstantAlphaIsExactForAnySampleCount) {
    const BoxCase b = linear_box(kField);
    const TransferFunction tf = ramp(0.0, 10.0, 0.3, 0.3);
    const Ray r = ray_through({0.0, -1.0, 1.5}, {1.3, 0.1, 2.9});
    double t0, t1;
    slab(r, b.lo, {1.5, 0.3, 3.25}, t0, t1);
    ASSERT_LT(t0, t1);
    for (int n : {1, 2, 7}) {
        Accum acc;
        integrate_box(r, t0, t1, b.lo, b.inv(), b.values.data(), shading(tf, n), acc);
        EXPECT_NEAR(acc.T, std::pow(0.7, t1 - t0), 1e-14) << n;
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(acc.E[k], kColour[k] * (1 - acc.T), 1e-14);
    }
    // The transfer function's unit: alpha refers to a slab `unit` thick.
    const TransferFunction tf2 = ramp(0.0, 10.0, 0.3, 0.3, 2.0);
    Accum acc;
    integrate_box(r, t0, t1, b.lo, b.inv(), b.values.data(), shading(tf2, 2), acc);
    EXPECT_NEAR(acc.T, std::pow(0.7, (t1 - t0) / 2), 1e-14);
}

TEST(IntegrateBox, LinearFieldMatchesTheClosedFormWithinTheMidpointBound) {
    const BoxCase b = linear_box(kField);
    const double vmin = 0.0, vmax = 4.0, a0 = 0.05, a1 = 0.95;
    const TransferFunction tf = ramp(vmin, vmax, a0, a1);
    std::mt19937_64 rng(51);
    std::uniform_real_distribution<double> u(0.0, 1.0), out(-3.0, 3.0);
    for (int i = 0; i < 100; ++i) {
        const Vec3 target{b.lo[0] + b.size[0] * u(rng), b.lo[1] + b.size[1] * u(rng),
                          b.lo[2] + b.size[2] * u(rng)};
        const Ray r =
            ray_through({target[0] + out(rng), target[1] + out(rng), target[2] - 4.0}, target);
        double t0, t1;
        const Vec3 hi{b.lo[0] + b.size[0], b.lo[1] + b.size[1], b.lo[2] + b.size[2]};
        slab(r, b.lo, hi, t0, t1);
        ASSERT_LT(t0, t1);
        const auto alpha = [&](double t) {
            return a0 + (a1 - a0) * (kField(at(r, t)) - vmin) / (vmax - vmin);
        };
        double err[2];
        int m = 0;
        for (int n : {2, 8}) {
            Accum acc;
            integrate_box(r, t0, t1, b.lo, b.inv(), b.values.data(), shading(tf, n), acc);
            const Depth d = optical_depth(alpha(t0), alpha(t1), t1 - t0, n);
            const double e = depth_of(acc) - d.exact;
            EXPECT_LE(std::fabs(e), 1.0001 * d.bound + 1e-13) << i << " n " << n;
            // tau is convex in t, so the midpoint rule never overestimates it.
            EXPECT_LE(e, 1e-13);
            for (int k = 0; k < 3; ++k) EXPECT_NEAR(acc.E[k], kColour[k] * (1 - acc.T), 1e-14);
            err[m++] = e;
        }
        // Second order: 4x the samples, 1/16 of the error (where the error is not rounding).
        if (std::fabs(err[0]) > 1e-9) {
            EXPECT_NEAR(err[0] / err[1], 16.0, 1.0) << i;
        }
    }
}

// With one sample, T = (1 - alpha(value))^len, so the sampled value can be read back.
double sampled_value(const Accum& acc, double len, double vmin, double vmax, double a0, double a1) {
    const double alpha = 1 - std::pow(acc.T, 1 / len);
    return vmin + (alpha - a0) / (a1 - a0) * (vmax - vmin);
}

TEST(IntegrateBox, SingleSampleValueIsTheTrilinearInterpolantAtTheMidpoint) {
    // Random corner values (not a linear field): the sample must be the trilinear
    // interpolant, written out here term by term, at the segment's midpoint.
    std::mt19937_64 rng(52);
    std::uniform_real_distribution<double> val(0.0, 1.0), u(0.05, 0.95), out(-2.0, 2.0);
    const double a0 = 0.1, a1 = 0.8;
    const TransferFunction tf = ramp(0.0, 1.0, a0, a1);
    for (int i = 0; i < 200; ++i) {
        BoxCase b{{0.0, 1.0, -1.0}, {1.0, 2.0, 0.5}, {}};
        for (double& v : b.values) v = val(rng);
        const Vec3 hi{1.0, 3.0, -0.5};
        const Vec3 target{u(rng), 1 + 2 * u(rng), -1 + 0.5 * u(rng)};
        const Ray r =
            ray_through({target[0] + out(rng), target[1] + out(rng), target[2] + 3.0}, target);
        double t0, t1;
        slab(r, b.lo, hi, t0, t1);
        ASSERT_LT(t0, t1);
        Accum acc;
        integrate_box(r, t0, t1, b.lo, b.inv(), b.values.data(), shading(tf, 1), acc);
        const Vec3 m = at(r, 0.5 * (t0 + t1));
        const double x = (m[0] - b.lo[0]) / b.size[0], y = (m[1] - b.lo[1]) / b.size[1],
                     z = (m[2] - b.lo[2]) / b.size[2];
        const double* v = b.values.data();
        const double want = v[0] * (1 - x) * (1 - y) * (1 - z) + v[1] * x * (1 - y) * (1 - z) +
                            v[2] * (1 - x) * y * (1 - z) + v[3] * x * y * (1 - z) +
                            v[4] * (1 - x) * (1 - y) * z + v[5] * x * (1 - y) * z +
                            v[6] * (1 - x) * y * z + v[7] * x * y * z;
        EXPECT_NEAR(sampled_value(acc, t1 - t0, 0.0, 1.0, a0, a1), want, 1e-10) << i;
    }
}

// A general cell whose corner values come from a linear field: with the exact inverse
// of the trilinear map every sample is the field at the sample's point.
struct GeneralCase {
    std::array<Vec3, 8> pos;
    std::array<double, 8> value;
    std::array<uint32_t, 8> id{0, 1, 2, 3, 4, 5, 6, 7};
};

GeneralCase general(const std::array<Vec3, 8>& pos, const Linear& f) {
    GeneralCase g{pos, {}};
    for (int c = 0; c < 8; ++c) g.value[c] = f(pos[c]);
    return g;
}

// Runs integrate_cell over the cell's (single) hit of ray r.
bool integrate_hit(const Ray& r, const GeneralCase& g, const Shading& sh, Accum& acc,
                   CellHit& hit) {
    const CellGeometry geo{g.pos.data(), g.id.data()};
    CellHit hits[6];
    if (intersect_cell(r, geo, triangulate_cell(geo), hits) != 1) return false;
    hit = hits[0];
    integrate_cell(r, hit, g.pos.data(), g.value.data(), sh, acc);
    return true;
}

TEST(IntegrateCell, ExactMappingReproducesALinearFieldInADeformedCell) {
    // A frustum has planar faces (so its triangulated faces are its faces) but no affine
    // trilinear map: the paper's linear parameter interpolation is off inside it, the
    // exact mapping is not.
    const GeneralCase g = general(frustum_cell(), kField);
    const double vmin = 0.0, vmax = 3.0, a0 = 0.1, a1 = 0.8;
    const TransferFunction tf = ramp(vmin, vmax, a0, a1);
    std::mt19937_64 rng(53);
    std::uniform_real_distribution<double> u(0.1, 0.9), out(-3.0, 3.0);
    double worst_linear = 0;
    for (int i = 0; i < 200; ++i) {
        const Vec3 target = trilinear_position(g.pos, {u(rng), u(rng), u(rng)});
        const Ray r =
            ray_through({target[0] + out(rng), target[1] + out(rng), target[2] + out(rng)}, target);
        Accum acc, lin;
        CellHit hit;
        ASSERT_TRUE(integrate_hit(r, g, shading(tf, 1, Mapping::Exact), acc, hit)) << i;
        const double len = hit.t1 - hit.t0;
        const double want = kField(at(r, 0.5 * (hit.t0 + hit.t1)));
        EXPECT_NEAR(sampled_value(acc, len, vmin, vmax, a0, a1), want, 1e-9) << i;
        ASSERT_TRUE(integrate_hit(r, g, shading(tf, 1, Mapping::Linear), lin, hit));
        worst_linear =
            std::max(worst_linear, std::fabs(sampled_value(lin, len, vmin, vmax, a0, a1) - want));
    }
    // The test can tell the two mappings apart.
    EXPECT_GT(worst_linear, 1e-3);
}

TEST(IntegrateCell, MatchesTheClosedFormWithinTheMidpointBound) {
    const double vmin = 0.0, vmax = 3.0, a0 = 0.05, a1 = 0.9;  // the field stays inside
    const TransferFunction tf = ramp(vmin, vmax, a0, a1);
    // The frustum with the exact mapping, and an affine cell with the paper's linear one
    // (exact there, because the parameters are linear in position).
    const double m[3][3] = {{0.8, 0.3, 0.0}, {-0.2, 1.1, 0.2}, {0.1, 0.0, 0.9}};
    const GeneralCase cases[2] = {general(frustum_cell(), kField),
                                  general(affine_cell(m, {0.2, -0.1, 0.0}), kField)};
    const Mapping mappings[2] = {Mapping::Exact, Mapping::Linear};
    std::mt19937_64 rng(54);
    std::uniform_real_distribution<double> u(0.1, 0.9), out(-3.0, 3.0);
    for (int c = 0; c < 2; ++c) {
        const GeneralCase& g = cases[c];
        for (int i = 0; i < 100; ++i) {
            const Vec3 target = trilinear_position(g.pos, {u(rng), u(rng), u(rng)});
            const Ray r = ray_through(
                {target[0] + out(rng), target[1] + out(rng), target[2] + out(rng)}, target);
            const auto alpha = [&](double t) {
                return a0 + (a1 - a0) * (kField(at(r, t)) - vmin) / (vmax - vmin);
            };
            for (int n : {2, 6}) {
                Accum acc;
                CellHit hit;
                ASSERT_TRUE(integrate_hit(r, g, shading(tf, n, mappings[c]), acc, hit));
                const Depth d = optical_depth(alpha(hit.t0), alpha(hit.t1), hit.t1 - hit.t0, n);
                EXPECT_LE(std::fabs(depth_of(acc) - d.exact), 1.0001 * d.bound + 1e-12)
                    << "case " << c << " ray " << i << " n " << n;
                for (int k = 0; k < 3; ++k) EXPECT_NEAR(acc.E[k], kColour[k] * (1 - acc.T), 1e-14);
            }
        }
    }
}

TEST(IntegrateCell, EmptyOrInvertedHitContributesNothing) {
    const GeneralCase g = general(frustum_cell(), kField);
    const TransferFunction tf = ramp(0.0, 2.0, 0.5, 0.5);
    const Ray r = ray_through({0.5, 0.5, -1.0}, {0.5, 0.5, 1.0});
    const CellHit inverted{1.2, 1.1, {0.5, 0.5, 0.1}, {0.5, 0.5, 0.0}};
    Accum acc;
    integrate_cell(r, inverted, g.pos.data(), g.value.data(), shading(tf, 2, Mapping::Exact), acc);
    EXPECT_EQ(acc.T, 1.0);
    EXPECT_EQ(acc.E[0], 0.0);
}

TEST(Shading, SkipsExactlyTheTransparentCells) {
    const TransferFunction tf({{1, 1, 1, 0.0}, {1, 1, 1, 0.0}, {1, 1, 1, 0.5}}, 0.0, 2.0, false);
    Shading sh = shading(tf, 2);
    const double low[8] = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8};  // alpha 0 up to 1.0
    const double high[8] = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 1.5};
    double nan_corner[8] = {1.5, 1.5, 1.5, 1.5, 1.5, 1.5, 1.5, 1.5};
    nan_corner[3] = std::nan("");
    EXPECT_TRUE(sh.skip(low));
    EXPECT_FALSE(sh.skip(high));
    EXPECT_TRUE(sh.skip(nan_corner));  // NaN interpolates to NaN: no data
    sh.style.opacity = 0.0;
    EXPECT_TRUE(sh.skip(high));
}

}  // namespace
}  // namespace amrstitch
