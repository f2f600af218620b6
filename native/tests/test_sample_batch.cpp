// Batched sample shading (core/sample_batch.h) against integrate_box, one crossing at a
// time: a ray's sequence of cube crossings gives bit-identical transparency and
// emission either way, over transfer functions with transparent, nearly transparent
// and opaque entries, log scales, tables of 2 and 3 entries, values outside their range
// and NaN ("no data"), every sample count that fits, float-rounded values too.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "core/integrate.h"
#include "core/ray_cell.h"
#include "core/sample_batch.h"
#include "core/transfer_function.h"
#include "test_util.h"

namespace amrstitch {
namespace {

using testing::ray_through;

Shading shading(const TransferFunction& tf, int samples) {
    Shading sh;
    sh.tf = &tf;
    sh.samples = samples;
    sh.inv_unit = 1.0 / tf.unit();
    return sh;
}

// A table whose entries cover what Accum::sample treats apart: alpha 0, below 1e-3
// (the log series), ordinary, 1 (fully opaque).
TransferFunction mixed_table(std::mt19937_64& rng, size_t entries, bool log_scale, double unit) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<std::array<double, 4>> rgba(entries);
    for (auto& e : rgba) {
        const double kind = u(rng);
        const double a = kind < 0.2 ? 0.0 : kind < 0.4 ? 1e-3 * u(rng) : kind < 0.9 ? u(rng) : 1.0;
        e = {u(rng), u(rng), 3.0 * u(rng), a};
    }
    return log_scale ? TransferFunction(rgba, 0.5, 40.0, true, unit)
                     : TransferFunction(rgba, -1.0, 2.0, false, unit);
}

// Corner values of a cube: mostly inside the table's range, some outside it on either
// side, some exactly at its ends, now and then NaN.
template <typename T>
std::array<T, 8> corner_values(std::mt19937_64& rng, const TransferFunction& tf) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::array<T, 8> v;
    for (T& x : v) {
        const double kind = u(rng);
        const double span = tf.vmax() - tf.vmin();
        double value = tf.vmin() + span * (1.4 * u(rng) - 0.2);
        if (kind < 0.05) value = tf.vmax();
        if (kind > 0.05 && kind < 0.1) value = tf.vmin();
        if (kind > 0.99) value = NAN;
        if (tf.log_scale() && kind > 0.95 && kind < 0.97) value = -1.0;  // log of <= 0
        x = static_cast<T>(value);
    }
    return v;
}

// One ray through a row of unit cubes along x, from (0, y, z) to (n, y', z'); each
// crossing's corner values are random. Returns the count of crossings compared.
template <typename T>
int compare_row(std::mt19937_64& rng, const TransferFunction& tf, int samples, int n) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const Ray r = ray_through({-0.5, 0.1 + 0.8 * u(rng), 0.1 + 0.8 * u(rng)},
                              {n + 0.5, 0.1 + 0.8 * u(rng), 0.1 + 0.8 * u(rng)});
    const Shading sh = shading(tf, samples);
    Accum one, batched;
    SampleBatch batch;
    const Vec3 inv{1, 1, 1};
    for (int i = 0; i < n; ++i) {
        const Vec3 lo{static_cast<double>(i), 0, 0};
        double ta, tb;
        if (!slab(r, lo, {lo[0] + 1, 1, 1}, ta, tb) || !(ta < tb)) continue;
        const std::array<T, 8> v = corner_values<T>(rng, tf);
        double vd[8];
        for (int c = 0; c < 8; ++c) vd[c] = static_cast<double>(v[c]);
        // The march skips cubes that Shading::skip finds transparent (NaN corners
        // among them); both ways must still agree on them.
        integrate_box(r, ta, tb, lo, inv, vd, sh, one);
        batch.add_box(r, ta, tb, lo, inv, vd, sh, batched);
    }
    batch.flush(sh, batched);
    EXPECT_TRUE(batch.empty());
    EXPECT_EQ(one.T, batched.T) << "samples " << samples << ", " << n << " cubes";
    for (int k = 0; k < 3; ++k) EXPECT_EQ(one.E[k], batched.E[k]) << k;
    return n;
}

TEST(SampleBatch, TakesPlainSamplesOnly) {
    const TransferFunction tf({{1, 1, 1, 0.5}, {1, 1, 1, 0.5}}, 0, 1, false);
    Shading sh = shading(tf, 2);
    EXPECT_TRUE(SampleBatch::takes(sh));
    sh.samples = SampleBatch::kCapacity;
    EXPECT_TRUE(SampleBatch::takes(sh));
    sh.samples = SampleBatch::kCapacity + 1;
    EXPECT_FALSE(SampleBatch::takes(sh));
    sh = shading(tf, 2);
    sh.plain_style = false;  // level weights: integrate_box applies them
    EXPECT_FALSE(SampleBatch::takes(sh));
    sh = shading(tf, 2);
    const PreintegratedTable pre(tf, LevelStyle{});
    sh.pre = &pre;
    EXPECT_FALSE(SampleBatch::takes(sh));
}

TEST(SampleBatch, EqualsOneCrossingAtATimeBitForBit) {
    std::mt19937_64 rng(20261224);
    for (int trial = 0; trial < 400; ++trial) {
        const bool log_scale = trial % 3 == 1;
        const size_t entries = trial % 5 == 0 ? 2 : (trial % 7 == 0 ? 3 : 256);
        const double unit = trial % 4 == 0 ? 0.37 : 1.0;
        const TransferFunction tf = mixed_table(rng, entries, log_scale, unit);
        const int samples = 1 + trial % SampleBatch::kCapacity;
        const int cubes = 1 + trial % 23;
        if (trial % 2 == 0) {
            compare_row<double>(rng, tf, samples, cubes);
        } else {
            compare_row<float>(rng, tf, samples, cubes);
        }
        if (::testing::Test::HasFailure()) {
            FAIL() << "trial " << trial << ": " << entries << " entries, log " << log_scale;
        }
    }
}

// Opaque everywhere: the transparency reaches 0 and stays there, as one at a time.
TEST(SampleBatch, OpaqueRunsEndAtZeroTransparency) {
    const TransferFunction tf({{0.2, 0.4, 0.6, 1.0}, {0.9, 0.1, 0.3, 0.999}}, 0, 1, false);
    std::mt19937_64 rng(7);
    for (int samples : {1, 2, 5}) compare_row<double>(rng, tf, samples, 20);
}

}  // namespace
}  // namespace amrstitch
