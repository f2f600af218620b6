// Value storage (ValueStorage in core/hierarchy.h): float32 storage keeps each value
// rounded to nearest, reads it back as that double everywhere (value(), box_values(), the
// region march), refuses values beyond float32's range with the box named, and takes
// float32 input without loss into either storage.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "core/hierarchy.h"
#include "core/hierarchy_error.h"

namespace amrstitch {
namespace {

const IndexBox kBox{{0, 0, 0}, {3, 4, 5}};
constexpr Index3 kStrides{1, 4, 20};  // x fastest over kBox

std::vector<double> random_values(uint32_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-3.0, 3.0);
    std::vector<double> v(static_cast<size_t>(kBox.num_cells()));
    for (double& x : v) x = std::exp(u(rng) * 10.0) * (u(rng) < 0 ? -1.0 : 1.0);
    return v;
}

template <typename T>
std::shared_ptr<Hierarchy> one_box(const std::vector<T>& values, ValueStorage storage) {
    HierarchyInfo info;
    info.source = "stored.npz";
    HierarchyBuilder b({0, 0, 0}, {1, 1, 1}, {}, IndexBox{}, info, storage);
    b.add_box(0, kBox, values.data(), kStrides);
    return b.finish();
}

TEST(ValueStorage, Float32RoundsToNearestAndReadsBackAsThatDouble) {
    const std::vector<double> v = random_values(7);
    const auto h = one_box(v, ValueStorage::Float32);
    ASSERT_EQ(h->storage(), ValueStorage::Float32);
    const BoxValues box = h->box_values(0, 0);
    ASSERT_NE(box.f32, nullptr);
    EXPECT_EQ(box.f64, nullptr);
    double vmin = INFINITY, vmax = -INFINITY;
    int rounded = 0;
    for (size_t i = 0; i < v.size(); ++i) {
        const float f = static_cast<float>(v[i]);
        // Round to nearest: no float lies closer to v[i].
        const float up = std::nextafter(f, INFINITY), down = std::nextafter(f, -INFINITY);
        EXPECT_LE(std::abs(static_cast<double>(f) - v[i]),
                  std::abs(static_cast<double>(up) - v[i]));
        EXPECT_LE(std::abs(static_cast<double>(f) - v[i]),
                  std::abs(static_cast<double>(down) - v[i]));
        EXPECT_EQ(h->value(i), static_cast<double>(f));
        EXPECT_EQ(box[static_cast<int64_t>(i)], static_cast<double>(f));
        rounded += static_cast<double>(f) != v[i];
        vmin = std::min(vmin, static_cast<double>(f));
        vmax = std::max(vmax, static_cast<double>(f));
    }
    EXPECT_GT(rounded, static_cast<int>(v.size()) / 2);  // random doubles: almost all round
    EXPECT_EQ(h->value_min(), vmin);
    EXPECT_EQ(h->value_max(), vmax);
    const auto h64 = one_box(v, ValueStorage::Float64);
    EXPECT_EQ(h64->memory_bytes() - h->memory_bytes(), 4 * v.size());
    EXPECT_EQ(h64->num_cells(), h->num_cells());
}

TEST(ValueStorage, Float32InputIsExactInEitherStorage) {
    std::vector<float> f;
    for (double x : random_values(11)) f.push_back(static_cast<float>(x));
    const auto h32 = one_box(f, ValueStorage::Float32);
    const auto h64 = one_box(f, ValueStorage::Float64);
    for (size_t i = 0; i < f.size(); ++i) {
        EXPECT_EQ(h32->value(i), static_cast<double>(f[i]));
        EXPECT_EQ(h64->value(i), static_cast<double>(f[i]));
    }
}

TEST(ValueStorage, StridedInputLandsXFastest) {
    // The same values given z fastest: the strides say where each one is.
    const std::vector<double> v = random_values(3);
    std::vector<double> zfast(v.size());
    const int64_t nx = 4, ny = 5, nz = 6;
    for (int64_t k = 0; k < nz; ++k)
        for (int64_t j = 0; j < ny; ++j)
            for (int64_t i = 0; i < nx; ++i)
                zfast[static_cast<size_t>(k + nz * (j + ny * i))] =
                    v[static_cast<size_t>(i + nx * (j + ny * k))];
    HierarchyBuilder b({0, 0, 0}, {1, 1, 1}, {}, IndexBox{}, HierarchyInfo{},
                       ValueStorage::Float32);
    b.add_box(0, kBox, zfast.data(), {ny * nz, nz, 1});
    const auto h = b.finish();
    for (size_t i = 0; i < v.size(); ++i) {
        EXPECT_EQ(h->value(i), static_cast<double>(static_cast<float>(v[i])));
    }
}

TEST(ValueStorage, BeyondFloat32RangeNamesTheBox) {
    std::vector<double> v = random_values(5);
    v[17] = -4e38;
    try {
        one_box(v, ValueStorage::Float32);
        FAIL() << "no error";
    } catch (const HierarchyError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("stored.npz: level 0 box 0"), std::string::npos) << what;
        EXPECT_NE(what.find("-4e+38"), std::string::npos) << what;
        EXPECT_NE(what.find("float64"), std::string::npos) << what;
    }
    EXPECT_EQ(one_box(v, ValueStorage::Float64)->value(17), -4e38);
    // The largest float itself is kept; NaN stays "no data"; an infinity is refused as
    // in float64 storage.
    v[17] = static_cast<double>(std::numeric_limits<float>::max());
    v[18] = std::numeric_limits<double>::quiet_NaN();
    const auto h = one_box(v, ValueStorage::Float32);
    EXPECT_EQ(h->value(17), v[17]);
    EXPECT_TRUE(std::isnan(h->value(18)));
    v[18] = INFINITY;
    EXPECT_THROW(one_box(v, ValueStorage::Float32), HierarchyError);
}

}  // namespace
}  // namespace amrstitch
