// Shared helpers of the C++ unit tests: cells of known shape, rays, a seeded RNG.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "core/hierarchy.h"
#include "core/index_box.h"
#include "core/ray_cell.h"
#include "core/trilinear.h"

namespace amrstitch::testing {

// Corner c of the unit cube, at parameters (c & 1, c >> 1 & 1, c >> 2 & 1).
inline Vec3 unit_corner(int c) {
    return {static_cast<double>(c & 1), static_cast<double>((c >> 1) & 1),
            static_cast<double>((c >> 2) & 1)};
}

// The affine image A * corner + b of the unit cube: a parallelepiped, whose trilinear map
// is affine, so its parameters are exactly linear in position.
inline std::array<Vec3, 8> affine_cell(const double (&a)[3][3], const Vec3& b) {
    std::array<Vec3, 8> p;
    for (int c = 0; c < 8; ++c) {
        const Vec3 u = unit_corner(c);
        for (int r = 0; r < 3; ++r)
            p[c][r] = b[r] + a[r][0] * u[0] + a[r][1] * u[1] + a[r][2] * u[2];
    }
    return p;
}

// A frustum: the bottom face is [0, 1]^2 at z = 0, the top face [0.2, 0.7] x [0.1, 0.9]
// at z = 1.5. Its faces are planar, so the triangulated faces the ray test uses are the
// cell's true faces, but its trilinear map is not affine.
inline std::array<Vec3, 8> frustum_cell() {
    std::array<Vec3, 8> p;
    for (int c = 0; c < 8; ++c) {
        const Vec3 u = unit_corner(c);
        if (c < 4) {
            p[c] = {u[0], u[1], 0.0};
        } else {
            p[c] = {0.2 + 0.5 * u[0], 0.1 + 0.8 * u[1], 1.5};
        }
    }
    return p;
}

// The unit cube with every corner moved by up to `amount` in each axis: a general
// (non-planar-faced) hexahedron that stays valid for amount < 0.25.
inline std::array<Vec3, 8> jittered_cell(std::mt19937_64& rng, double amount) {
    std::uniform_real_distribution<double> d(-amount, amount);
    std::array<Vec3, 8> p;
    for (int c = 0; c < 8; ++c) {
        const Vec3 u = unit_corner(c);
        p[c] = {u[0] + d(rng), u[1] + d(rng), u[2] + d(rng)};
    }
    return p;
}

inline Ray make_ray(const Vec3& o, const Vec3& d) {
    Ray r;
    r.o = o;
    r.d = d;
    finish_ray(r);
    r.tmin = 0.0;
    r.tmax = INFINITY;
    return r;
}

// The ray from `from` through `to`.
inline Ray ray_through(const Vec3& from, const Vec3& to) {
    return make_ray(from, {to[0] - from[0], to[1] - from[1], to[2] - from[2]});
}

inline Vec3 at(const Ray& r, double t) {
    return {r.o[0] + t * r.d[0], r.o[1] + t * r.d[1], r.o[2] + t * r.d[2]};
}

inline double distance(const Vec3& a, const Vec3& b) {
    const double x = a[0] - b[0], y = a[1] - b[1], z = a[2] - b[2];
    return std::sqrt(x * x + y * y + z * z);
}

// Two levels (ratio 2): level 0 is 8^3 cells of size 1, level 1 refines the level-0
// cells 2..5 (one cell of buffer to the boundary of level 0 on every side, as nesting
// needs). The field is smooth, so every cell carries colour.
inline std::shared_ptr<const Hierarchy> two_levels() {
    HierarchyInfo info;
    info.source = "<test>";
    HierarchyBuilder b({0, 0, 0}, {1, 1, 1}, {2}, IndexBox{{0, 0, 0}, {7, 7, 7}}, info);
    const auto fill = [&](int level, const IndexBox& box) {
        const double dx = level == 0 ? 1.0 : 0.5;
        std::vector<double> v;
        for (int64_t k = box.lo[2]; k <= box.hi[2]; ++k)
            for (int64_t j = box.lo[1]; j <= box.hi[1]; ++j)
                for (int64_t i = box.lo[0]; i <= box.hi[0]; ++i) {
                    const double x = (i + 0.5) * dx, y = (j + 0.5) * dx, z = (k + 0.5) * dx;
                    v.push_back(1.0 + std::sin(0.7 * x) * std::cos(0.5 * y) + 0.1 * z);
                }
        b.add_box(level, box, v.data(), {1, box.extent(0), box.extent(0) * box.extent(1)});
    };
    fill(0, IndexBox{{0, 0, 0}, {7, 7, 7}});
    fill(1, IndexBox{{4, 4, 4}, {11, 11, 11}});
    return b.finish();
}

}  // namespace amrstitch::testing
