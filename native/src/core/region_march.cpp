#include "core/region_march.h"

#include <algorithm>
#include <cmath>

namespace amrstitch {
namespace {

// The 8 corner values of the cube whose lower corner is d (corner order of mesh.h), as
// doubles whatever the storage.
template <typename T>
inline void cube_corners(const T* d, int64_t sx, int64_t sxy, double* v) {
    v[0] = d[0];
    v[1] = d[1];
    v[2] = d[sx];
    v[3] = d[sx + 1];
    v[4] = d[sxy];
    v[5] = d[sxy + 1];
    v[6] = d[sxy + sx];
    v[7] = d[sxy + sx + 1];
}

template <typename T>
void transparent_cubes_in(const RegionMarch& R, const T* data, const Shading& sh,
                          std::vector<uint64_t>& bits) {
    const IndexBox cubes{R.clo, R.chi};
    bits.assign(static_cast<size_t>((cubes.num_cells() + 63) / 64), 0);
    const int64_t sx = R.stride[1], sxy = R.stride[2];
    int64_t n = 0;
    double v[8];
    for (int64_t k = R.clo[2]; k <= R.chi[2]; ++k) {
        for (int64_t j = R.clo[1]; j <= R.chi[1]; ++j) {
            const T* d = data + (R.clo[0] - R.blo[0]) + sx * (j - R.blo[1]) + sxy * (k - R.blo[2]);
            for (int64_t i = R.clo[0]; i <= R.chi[0]; ++i, ++d, ++n) {
                cube_corners(d, sx, sxy, v);
                if (sh.skip(v)) bits[static_cast<size_t>(n >> 6)] |= uint64_t{1} << (n & 63);
            }
        }
    }
}

template <typename T>
void march_region_in(const Ray& ray, double a, double b, const RegionMarch& R, const T* data,
                     const Shading& sh, Accum& acc, Crossings& count) {
    Index3 c;
    double tn[3];
    int step[3];
    for (int k = 0; k < 3; ++k) {
        const double p = ray.o[k] + a * ray.d[k];
        double q = std::floor((p - R.coord(k, R.clo[k])) * R.inv[k]);
        const double n = static_cast<double>(R.chi[k] - R.clo[k]);
        q = q < 0 ? 0 : (q > n ? n : q);
        c[k] = R.clo[k] + static_cast<int64_t>(q);
        // Fix the cube up with the planes' t (the one the ray is in just after a).
        const double o = ray.o[k], id = ray.invd[k];
        if (ray.d[k] > 0) {
            while (c[k] < R.chi[k] && (R.coord(k, c[k] + 1) - o) * id <= a) ++c[k];
            while (c[k] > R.clo[k] && (R.coord(k, c[k]) - o) * id > a) --c[k];
            step[k] = 1;
            tn[k] = (R.coord(k, c[k] + 1) - o) * id;
        } else if (ray.d[k] < 0) {
            while (c[k] > R.clo[k] && (R.coord(k, c[k]) - o) * id <= a) --c[k];
            while (c[k] < R.chi[k] && (R.coord(k, c[k] + 1) - o) * id > a) ++c[k];
            step[k] = -1;
            tn[k] = (R.coord(k, c[k]) - o) * id;
        } else {
            while (c[k] < R.chi[k] && R.coord(k, c[k] + 1) <= o) ++c[k];
            while (c[k] > R.clo[k] && R.coord(k, c[k]) > o) --c[k];
            step[k] = 0;
            tn[k] = INFINITY;
        }
    }
    int64_t base =
        (c[0] - R.blo[0]) + R.stride[1] * (c[1] - R.blo[1]) + R.stride[2] * (c[2] - R.blo[2]);
    int64_t cube =
        (c[0] - R.clo[0]) + R.cstride[1] * (c[1] - R.clo[1]) + R.cstride[2] * (c[2] - R.clo[2]);
    const int64_t sx = R.stride[1], sxy = R.stride[2];
    double t = a;
    double v[8];
    for (;;) {
        const int m = tn[0] <= tn[1] ? (tn[0] <= tn[2] ? 0 : 2) : (tn[1] <= tn[2] ? 1 : 2);
        const double te = std::min(tn[m], b);
        // Cubes outside the ray's range are stepped over, not sampled: their crossings
        // still place the samples of a cube that straddles a limit.
        if (te > t && te > ray.cut0 && t < ray.cut1 && !(R.clear[cube >> 6] >> (cube & 63) & 1)) {
            cube_corners(data + base, sx, sxy, v);
            const Vec3 lo{R.coord(0, c[0]), R.coord(1, c[1]), R.coord(2, c[2])};
            integrate_box(ray, t, te, lo, R.inv, v, sh, acc);
            ++count.shaded;
        }
        if (te > t) {
            ++count.all;
            t = te;
        }
        if (!(tn[m] < b) || !(t < ray.cut1)) break;
        c[m] += step[m];
        if (c[m] < R.clo[m] || c[m] > R.chi[m]) break;
        base += step[m] * R.stride[m];
        cube += step[m] * R.cstride[m];
        tn[m] = (R.coord(m, step[m] > 0 ? c[m] + 1 : c[m]) - ray.o[m]) * ray.invd[m];
    }
}

}  // namespace

void transparent_cubes(const RegionMarch& R, const Shading& sh, std::vector<uint64_t>& bits) {
    if (R.data32) {
        transparent_cubes_in(R, R.data32, sh, bits);
    } else {
        transparent_cubes_in(R, R.data, sh, bits);
    }
}

void march_region(const Ray& ray, double a, double b, const RegionMarch& R, const Shading& sh,
                  Accum& acc, Crossings& count) {
    if (R.data32) {
        march_region_in(ray, a, b, R, R.data32, sh, acc, count);
    } else {
        march_region_in(ray, a, b, R, R.data, sh, acc, count);
    }
}

bool all_set(const std::vector<uint64_t>& bits, int64_t n) {
    for (int64_t w = 0; w < n / 64; ++w) {
        if (bits[static_cast<size_t>(w)] != ~uint64_t{0}) return false;
    }
    const int64_t rest = n % 64;
    return rest == 0 || bits[static_cast<size_t>(n / 64)] == (uint64_t{1} << rest) - 1;
}

namespace {

// A march over the cubes `cubes` of `level` whose corner values are `data`, laid out
// x fastest over the points lo.. with `nx` by `ny` points per layer.
RegionMarch make_march(const Hierarchy& h, int level, const IndexBox& cubes, BoxValues data,
                       const Index3& lo, int64_t nx, int64_t ny) {
    const Vec3& dx = h.level(level).dx;
    RegionMarch rc;
    rc.data = data.f64;
    rc.data32 = data.f32;
    rc.clear = nullptr;
    rc.blo = lo;
    rc.stride = {1, nx, nx * ny};
    rc.clo = cubes.lo;
    rc.chi = cubes.hi;
    rc.cstride = {1, cubes.extent(0), cubes.extent(0) * cubes.extent(1)};
    rc.org = h.origin();
    rc.dx = dx;
    rc.inv = {1.0 / dx[0], 1.0 / dx[1], 1.0 / dx[2]};
    return rc;
}

}  // namespace

RegionMarch region_march(const Hierarchy& h, const RegularRegion& r) {
    const IndexBox& box = h.level(r.level).boxes[static_cast<size_t>(r.box)];
    return make_march(h, r.level, r.cubes, h.box_values(r.level, r.box), box.lo, box.extent(0),
                      box.extent(1));
}

RegionMarch block_march(const Hierarchy& h, const DualBlocks& blocks, const DualBlock& b) {
    // A block stores its own corner values: one more point than cubes along each axis.
    return make_march(h, b.level, b.cubes, blocks.data(b), b.cubes.lo, b.cubes.extent(0) + 1,
                      b.cubes.extent(1) + 1);
}

}  // namespace amrstitch
