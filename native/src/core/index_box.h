// Integer index boxes of one AMR level (inclusive lo/hi, x fastest in memory).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace amrstitch {

using Index3 = std::array<int64_t, 3>;
using Vec3 = std::array<double, 3>;

struct IndexBox {
    Index3 lo{0, 0, 0};
    Index3 hi{-1, -1, -1};

    int64_t extent(int axis) const { return hi[axis] - lo[axis] + 1; }
    bool empty() const { return extent(0) <= 0 || extent(1) <= 0 || extent(2) <= 0; }
    int64_t num_cells() const { return empty() ? 0 : extent(0) * extent(1) * extent(2); }

    bool contains(const Index3& p) const {
        return p[0] >= lo[0] && p[0] <= hi[0] && p[1] >= lo[1] && p[1] <= hi[1] && p[2] >= lo[2] &&
               p[2] <= hi[2];
    }
    bool contains(const IndexBox& o) const {
        for (int a = 0; a < 3; ++a) {
            if (o.lo[a] < lo[a] || o.hi[a] > hi[a]) return false;
        }
        return true;
    }
    // Offset of cell p inside the box's x-fastest array.
    int64_t flat_offset(const Index3& p) const {
        return (p[0] - lo[0]) + extent(0) * ((p[1] - lo[1]) + extent(1) * (p[2] - lo[2]));
    }

    IndexBox intersection(const IndexBox& o) const;
    IndexBox grown(int64_t n) const;
    IndexBox coarsened(int64_t ratio) const;
    IndexBox refined(int64_t ratio) const;
    bool aligned_to(int64_t ratio) const;
};

// Each index plus one: the upper lattice corner of a cube range's last cube.
inline Index3 plus1(const Index3& i) { return {i[0] + 1, i[1] + 1, i[2] + 1}; }

// The 8 corners of the axis-aligned box [lo, hi], corner c taking hi on axis k where bit
// k of c is set (the corner order of mesh.h).
inline void box_corners(const Vec3& lo, const Vec3& hi, Vec3 out[8]) {
    for (int c = 0; c < 8; ++c) {
        out[c] = {(c & 1) ? hi[0] : lo[0], (c & 2) ? hi[1] : lo[1], (c & 4) ? hi[2] : lo[2]};
    }
}

// floor(a / b) for b > 0, also for negative a.
inline int64_t floor_div(int64_t a, int64_t b) {
    int64_t q = a / b;
    return (a % b != 0 && a < 0) ? q - 1 : q;
}

std::string to_string(const IndexBox& box);

// a minus b as at most six disjoint boxes (appended to out).
void subtract(const IndexBox& a, const IndexBox& b, std::vector<IndexBox>& out);

}  // namespace amrstitch
