// Emission-absorption compositing (core/segment.h): one Riemann-sum sample against the
// closed form o = 1 - (1 - a)^ds, and the merge of adjacent segments (equations 3, 4).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/segment.h"

namespace amrstitch {
namespace {

// The slab opacity in long double, from the definition.
long double closed_form_opacity(long double a, long double ds) {
    if (a >= 1) return 1;
    return -std::expm1(ds * std::log1p(-a));
}

TEST(AccumSample, MatchesTheClosedFormAcrossAlphaAndLength) {
    // Alphas and lengths on both sides of the series/exp switch points (a = 1e-3,
    // ds * log(1 - a) = -1/16).
    const double alphas[] = {1e-12, 1e-7,   1e-4, 9.99e-4, 1e-3, 1.001e-3, 0.01,
                             0.06,  0.0625, 0.2,  0.5,     0.9,  0.999999, 1.0};
    const double lengths[] = {1e-9, 1e-4, 0.01, 0.25, 0.5, 1.0, 1.01, 3.0, 40.0};
    for (double a : alphas) {
        for (double ds : lengths) {
            Accum acc;
            const double c[4] = {0.25, 0.5, 1.0, a};
            acc.sample(c, ds);
            const long double o = closed_form_opacity(a, ds);
            // E carries o to high relative precision (also where o is far below the
            // rounding of T = 1 - o); T is right to its own rounding. The bound is
            // 2.5e-13, not segment.h's stated 1e-13: its log1p series for a < 1e-3 stops
            // at a^4 / 4, so just below a = 1e-3 it is off by a^4 / 5 = 2e-13 relative.
            const double tol = 2.5e-13 * static_cast<double>(o);
            EXPECT_NEAR(acc.T, static_cast<double>(1 - o),
                        1e-13 * static_cast<double>(1 - o) + 3e-16)
                << "a " << a << " ds " << ds;
            EXPECT_NEAR(acc.E[0], 0.25 * static_cast<double>(o), 0.25 * tol);
            EXPECT_NEAR(acc.E[1], 0.5 * static_cast<double>(o), 0.5 * tol);
            EXPECT_NEAR(acc.E[2], static_cast<double>(o), tol);
        }
    }
}

TEST(AccumSample, OpaqueAlphaBlocksEverythingBehind) {
    Accum acc;
    const double opaque[4] = {1, 0, 0, 1.0}, behind[4] = {0, 1, 0, 0.5};
    acc.sample(opaque, 1e-6);
    EXPECT_EQ(acc.T, 0.0);
    EXPECT_EQ(acc.E[0], 1.0);
    acc.sample(behind, 1.0);
    EXPECT_EQ(acc.E[1], 0.0);
}

TEST(AccumSample, NothingForEmptyLengthOrZeroAlpha) {
    const double c[4] = {1, 1, 1, 0.5}, clear[4] = {1, 1, 1, 0.0};
    for (double ds : {0.0, -1.0, std::nan(""), -HUGE_VAL}) {
        Accum acc;
        acc.sample(c, ds);
        EXPECT_EQ(acc.T, 1.0) << ds;
        EXPECT_EQ(acc.E[0], 0.0) << ds;
    }
    Accum acc;
    acc.sample(clear, HUGE_VAL);  // no 0 * inf
    EXPECT_EQ(acc.T, 1.0);
    EXPECT_EQ(acc.E[0], 0.0);
}

TEST(AccumSample, ConstantColourEmitsColourTimesOpacityOfTheWhole) {
    // For one colour, front-to-back compositing of any samples gives E = C (1 - T):
    // what the emitted light of a homogeneous-colour medium must be.
    std::mt19937_64 rng(41);
    std::uniform_real_distribution<double> alpha(0.0, 0.9), len(0.0, 0.5);
    Accum acc;
    double t = 1.0;
    for (int i = 0; i < 1000; ++i) {
        const double a = alpha(rng), ds = len(rng);
        const double c[4] = {0.3, 0.6, 0.9, a};
        acc.sample(c, ds);
        t *= std::pow(1.0 - a, ds);
    }
    EXPECT_NEAR(acc.T, t, 1e-12 * t);
    EXPECT_NEAR(acc.E[0], 0.3 * (1 - acc.T), 1e-14);
    EXPECT_NEAR(acc.E[2], 0.9 * (1 - acc.T), 1e-14);
}

TEST(AccumSample, SplittingASlabChangesNothing) {
    // (1 - a)^ds composes multiplicatively: two half samples equal one whole one.
    for (double a : {1e-5, 0.01, 0.3, 0.95}) {
        const double c[4] = {1, 1, 1, a};
        Accum whole, halves;
        whole.sample(c, 0.8);
        halves.sample(c, 0.4);
        halves.sample(c, 0.4);
        EXPECT_NEAR(whole.T, halves.T, 1e-14) << a;
        EXPECT_NEAR(whole.E[0], halves.E[0], 1e-14) << a;
    }
}

TEST(AccumMerge, FollowsEquationsThreeAndFour) {
    Accum acc;
    acc.T = 0.5;
    acc.E[0] = 0.1;
    acc.E[1] = 0.2;
    acc.E[2] = 0.3;
    const double e2[3] = {0.4, 0.2, 0.0};
    acc.merge(0.25, e2);
    EXPECT_DOUBLE_EQ(acc.T, 0.125);         // T1 T2
    EXPECT_DOUBLE_EQ(acc.E[0], 0.1 + 0.2);  // E1 + T1 E2
    EXPECT_DOUBLE_EQ(acc.E[1], 0.2 + 0.1);
    EXPECT_DOUBLE_EQ(acc.E[2], 0.3);
}

TEST(AccumMerge, IsAssociativeAndOrderMatters) {
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < 200; ++i) {
        double T[3], E[3][3];
        for (int s = 0; s < 3; ++s) {
            T[s] = u(rng);
            for (int k = 0; k < 3; ++k) E[s][k] = u(rng) * (1 - T[s]);
        }
        // ((1 2) 3)
        Accum left;
        left.merge(T[0], E[0]);
        left.merge(T[1], E[1]);
        left.merge(T[2], E[2]);
        // (1 (2 3))
        Accum tail;
        tail.merge(T[1], E[1]);
        tail.merge(T[2], E[2]);
        Accum right;
        right.merge(T[0], E[0]);
        right.merge(tail.T, tail.E);
        EXPECT_NEAR(left.T, right.T, 1e-15);
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(left.E[k], right.E[k], 1e-15);
        // Back to front is a different image unless the nearer segment is clear.
        Accum swapped;
        swapped.merge(T[1], E[1]);
        swapped.merge(T[0], E[0]);
        const double want = E[1][0] + T[1] * E[0][0];
        EXPECT_NEAR(swapped.E[0], want, 1e-15);
    }
}

TEST(AccumMerge, MergingSampledSegmentsEqualsSamplingTheWhole) {
    // A ray through two cells: sampling both into one accumulator, or each into its own
    // segment and merging the segments front to back, must give the same pixel.
    const double c1[4] = {1.0, 0.2, 0.1, 0.3}, c2[4] = {0.1, 0.5, 1.0, 0.6};
    Accum whole, s1, s2;
    for (int i = 0; i < 4; ++i) whole.sample(c1, 0.1);
    for (int i = 0; i < 3; ++i) whole.sample(c2, 0.2);
    for (int i = 0; i < 4; ++i) s1.sample(c1, 0.1);
    for (int i = 0; i < 3; ++i) s2.sample(c2, 0.2);
    s1.merge(s2.T, s2.E);
    EXPECT_NEAR(s1.T, whole.T, 1e-15);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(s1.E[k], whole.E[k], 1e-15);
}

}  // namespace
}  // namespace amrstitch
