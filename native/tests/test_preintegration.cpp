// The pre-integrated transfer function (core/preintegration.h) against integrals taken
// here independently, with fine midpoint sums over the transfer function's own lookup:
// a constant value (closed form), value ramps inside and across table entries, beyond
// the table's ends, with level weights, and whole crossings through integrate_box.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "core/integrate.h"
#include "core/preintegration.h"
#include "core/transfer_function.h"

namespace amrstitch {
namespace {

// Colour and alpha varying across 5 entries (alpha 0 at the first, up to 0.95).
TransferFunction table_tf(double unit = 1.0) {
    return TransferFunction({{0.1, 0.2, 0.9, 0.0},
                             {0.3, 0.9, 0.4, 0.2},
                             {1.0, 0.8, 0.1, 0.6},
                             {0.9, 0.1, 0.1, 0.95},
                             {0.5, 0.5, 0.5, 0.3}},
                            -1.0, 3.0, false, unit);
}

// Emission-absorption along a piece of `len` opacity units over which the value runs
// linearly from va to vb: a fine midpoint sum of the continuous model with the
// transfer function's lookup (and level transform), each step composited exactly.
Accum reference_piece(const TransferFunction& tf, const LevelStyle& style, double va, double vb,
                      double len, int steps = 200000) {
    Accum acc;
    const double h = len / steps;
    for (int i = 0; i < steps; ++i) {
        const double v = va + (i + 0.5) / steps * (vb - va);
        double c[4];
        tf.lookup(v, c);
        TransferFunction::apply_level(style, c);
        const double tau = -std::log1p(-std::min(c[3], 1.0 - 0x1p-52));
        const double o = -std::expm1(-tau * h);
        for (int k = 0; k < 3; ++k) acc.E[k] += acc.T * o * c[k];
        acc.T *= 1.0 - o;
    }
    return acc;
}

Accum table_piece(const TransferFunction& tf, const LevelStyle& style, double va, double vb,
                  double len) {
    const PreintegratedTable pre(tf, style);
    Accum acc;
    pre.piece(pre.position(tf, va), pre.position(tf, vb), len, acc);
    return acc;
}

TEST(Preintegration, ConstantValueIsTheClosedForm) {
    const TransferFunction tf = table_tf();
    for (double v : {-2.0, -1.0, -0.3, 0.0, 0.77, 1.5, 2.2, 3.0, 9.0}) {
        for (double len : {1e-6, 0.01, 0.5, 3.0}) {
            double c[4];
            tf.lookup(v, c);
            const double T = std::pow(1 - c[3], len);
            const Accum acc = table_piece(tf, {}, v, v, len);
            // The table is linear between nodes in tau, not in alpha: between entries a
            // constant value's tau is off by the interpolation of -ln(1 - a).
            const double tol = 2e-3 * (1 - T) + 1e-15;
            EXPECT_NEAR(acc.T, T, tol) << v << " " << len;
            for (int k = 0; k < 3; ++k) EXPECT_NEAR(acc.E[k], c[k] * (1 - T), tol) << v;
        }
    }
    // At the table's nodes the tabulated values are the transfer function's own.
    for (double v : {-1.0, 0.0, 1.0, 2.0, 3.0, 0.25}) {
        double c[4];
        tf.lookup(v, c);
        const Accum acc = table_piece(tf, {}, v, v, 0.5);
        EXPECT_NEAR(acc.T, std::pow(1 - c[3], 0.5), 1e-14) << v;
    }
}

TEST(Preintegration, RampsMatchTheContinuousModel) {
    const TransferFunction tf = table_tf();
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> value(-1.6, 3.6), length(0.01, 2.0);
    int transparent = 0;
    for (int trial = 0; trial < 60; ++trial) {
        const double va = value(rng), vb = value(rng), len = length(rng);
        const Accum ref = reference_piece(tf, {}, va, vb, len);
        const Accum got = table_piece(tf, {}, va, vb, len);
        // The model ignores where in the piece the colour lies (it attenuates the
        // extinction-weighted mean colour as a whole): exact for the optical depth, off
        // in the emission by at most the colour's spread times the piece's opacity^2.
        EXPECT_NEAR(got.T, ref.T, 2e-3 * (1 - ref.T) + 1e-12) << va << " " << vb << " " << len;
        const double o = 1 - ref.T;
        for (int k = 0; k < 3; ++k) {
            EXPECT_NEAR(got.E[k], ref.E[k], 0.5 * o * o + 2e-3 * o + 1e-12)
                << k << " " << va << " " << vb << " " << len;
        }
        transparent += ref.T == 1.0 ? 1 : 0;
    }
    EXPECT_LT(transparent, 10);
}

TEST(Preintegration, ThinPiecesConvergeToTheContinuousModel) {
    // Cut one ramp into n pieces: the emission's ordering error falls as the pieces'
    // opacity does, so n = 64 is much closer than n = 1 (level weights that keep alpha
    // below 1; where they clamp it to 1, tau jumps to its cap, see the header).
    const TransferFunction tf = table_tf();
    const LevelStyle style{0.8, 0.6};
    const double va = -0.4, vb = 2.9, len = 1.7;
    const Accum ref = reference_piece(tf, style, va, vb, len);
    const PreintegratedTable pre(tf, style);
    double err[2];
    int m = 0;
    for (int n : {1, 64}) {
        Accum acc;
        for (int i = 0; i < n; ++i) {
            const double a = va + (vb - va) * i / n, b = va + (vb - va) * (i + 1) / n;
            pre.piece(pre.position(tf, a), pre.position(tf, b), len / n, acc);
        }
        EXPECT_NEAR(acc.T, ref.T, 2e-3 * (1 - ref.T));
        err[m++] = std::fabs(acc.E[0] - ref.E[0]) + std::fabs(acc.E[1] - ref.E[1]) +
                   std::fabs(acc.E[2] - ref.E[2]);
    }
    // Measured: 3.9e-2 and 2.4e-5 (the table's own tolerance is the floor below that).
    EXPECT_LT(err[1], 2e-3 * err[0]) << err[0] << " " << err[1];
    EXPECT_LT(err[1], 5e-5);
}

TEST(Preintegration, MeanIsSymmetricAndContinuous) {
    const TransferFunction tf = table_tf();
    const PreintegratedTable pre(tf, {});
    std::array<double, 4> ab, ba, near, at;
    pre.mean(0.3, 2.7, ab);
    pre.mean(2.7, 0.3, ba);
    for (int k = 0; k < 4; ++k) EXPECT_EQ(ab[k], ba[k]);
    // Across a node and across the table's end, a tiny interval's mean is the value there.
    for (double f : {1.0, 0.25, 0.0, 4.0}) {
        pre.mean(f - 1e-9, f + 1e-9, near);
        at = pre.at(f);
        for (int k = 0; k < 4; ++k) EXPECT_NEAR(near[k], at[k], 1e-7 * (1 + at[k])) << f;
    }
}

TEST(Preintegration, LogScaleNonPositiveValuesAreBelowTheRange) {
    const TransferFunction tf({{1, 0, 0, 0.5}, {0, 0, 1, 0.9}}, 1.0, 100.0, true);
    const PreintegratedTable pre(tf, {});
    Accum zero, low;
    pre.piece(pre.position(tf, 0.0), pre.position(tf, 0.0), 1.0, zero);
    pre.piece(pre.position(tf, 0.5), pre.position(tf, 0.5), 1.0, low);
    EXPECT_NEAR(zero.T, 0.5, 1e-14);
    EXPECT_NEAR(low.T, 0.5, 1e-14);
    EXPECT_NEAR(zero.E[0], 0.5, 1e-14);
}

TEST(Preintegration, BoxCrossingMatchesTheFineSum) {
    // A crossing of a unit cube with a linear field: the value is linear along the ray,
    // so one pre-integrated piece has only the emission-ordering error, and pieces at
    // the ray's range limits composite to the whole crossing's optical depth.
    const TransferFunction tf = table_tf(0.5);
    double v[8];
    for (int c = 0; c < 8; ++c) v[c] = -0.5 + 1.1 * (c & 1) + 0.9 * ((c >> 1) & 1) + 1.3 * (c >> 2);
    Ray r;
    r.o = {-1.0, 0.2, 0.1};
    r.d = {1.0, 0.3, 0.5};
    finish_ray(r);
    double ta, tb;
    ASSERT_TRUE(slab(r, {0, 0, 0}, {1, 1, 1}, ta, tb));
    const PreintegratedTable pre(tf, {});
    Shading sh;
    sh.tf = &tf;
    sh.inv_unit = 1.0 / tf.unit();
    sh.pre = &pre;
    auto field = [&](double t) {
        const Vec3 x{r.o[0] + t * r.d[0], r.o[1] + t * r.d[1], r.o[2] + t * r.d[2]};
        return trilinear(v, x[0], x[1], x[2]);
    };
    const Accum ref = reference_piece(tf, {}, field(ta), field(tb), (tb - ta) / tf.unit());
    for (int n : {1, 3}) {
        sh.samples = n;
        Accum acc;
        integrate_box(r, ta, tb, {0, 0, 0}, {1, 1, 1}, v, sh, acc);
        EXPECT_NEAR(acc.T, ref.T, 2e-3 * (1 - ref.T)) << n;
        // Split by the ray's range at an arbitrary t: the two parts' depths add up.
        Ray front = r, back = r;
        front.cut1 = back.cut0 = ta + 0.37 * (tb - ta);
        Accum f, b;
        integrate_box(front, ta, tb, {0, 0, 0}, {1, 1, 1}, v, sh, f);
        integrate_box(back, ta, tb, {0, 0, 0}, {1, 1, 1}, v, sh, b);
        EXPECT_NEAR(f.T * b.T, acc.T, 1e-12) << n;
        EXPECT_LT(f.T, 1.0);
        EXPECT_LT(b.T, 1.0);
    }
}

}  // namespace
}  // namespace amrstitch
