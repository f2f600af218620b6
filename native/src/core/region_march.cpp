#include "core/region_march.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "core/sample_batch.h"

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

size_t words(int64_t bits) { return static_cast<size_t>((bits + 63) / 64); }

// Groups of kGroup^3 cubes along each axis of a cube range.
Index3 group_extent(const IndexBox& cubes) {
    Index3 g;
    for (int k = 0; k < 3; ++k) g[k] = (cubes.extent(k) + kGroup - 1) >> kGroupShift;
    return g;
}

template <typename T>
void transparent_cubes_in(const RegionMarch& R, const T* data, const Shading& sh,
                          std::vector<uint64_t>& bits) {
    const IndexBox cubes{R.clo, R.chi};
    const size_t nwords = words(cubes.num_cells());
    bits.assign(transparency_words(cubes), 0);
    // Groups start transparent; any cube that is not clears its group's bit.
    uint64_t* groups = bits.data() + nwords;
    std::fill(groups, bits.data() + bits.size(), ~uint64_t{0});
    const int64_t sx = R.stride[1], sxy = R.stride[2];
    int64_t n = 0;
    double v[8];
    for (int64_t k = R.clo[2]; k <= R.chi[2]; ++k) {
        for (int64_t j = R.clo[1]; j <= R.chi[1]; ++j) {
            const T* d = data + (R.clo[0] - R.blo[0]) + sx * (j - R.blo[1]) + sxy * (k - R.blo[2]);
            const int64_t grow = R.gstride[1] * ((j - R.clo[1]) >> kGroupShift) +
                                 R.gstride[2] * ((k - R.clo[2]) >> kGroupShift);
            for (int64_t i = R.clo[0]; i <= R.chi[0]; ++i, ++d, ++n) {
                cube_corners(d, sx, sxy, v);
                if (sh.skip(v)) {
                    bits[static_cast<size_t>(n >> 6)] |= uint64_t{1} << (n & 63);
                } else {
                    const int64_t g = grow + ((i - R.clo[0]) >> kGroupShift);
                    groups[g >> 6] &= ~(uint64_t{1} << (g & 63));
                }
            }
        }
    }
}

inline bool bit(const uint64_t* bits, int64_t n) { return bits[n >> 6] >> (n & 63) & 1; }

// Ray parameter of the plane by which the ray leaves cube c along axis k (step: the
// ray's direction along k, +1 or -1): the one expression the march and the group skip
// share, so a skip lands on the very t the march reaches.
inline double exit_plane_t(const RegionMarch& R, const Ray& ray, int k, int64_t c, int step) {
    return (R.coord(k, step > 0 ? c + 1 : c) - ray.o[k]) * ray.invd[k];
}

// Index of cube c in the data, in the cube bits and in the group bits.
inline int64_t data_index(const RegionMarch& R, const Index3& c) {
    return (c[0] - R.blo[0]) + R.stride[1] * (c[1] - R.blo[1]) + R.stride[2] * (c[2] - R.blo[2]);
}
inline int64_t cube_index(const RegionMarch& R, const Index3& c) {
    return (c[0] - R.clo[0]) + R.cstride[1] * (c[1] - R.clo[1]) + R.cstride[2] * (c[2] - R.clo[2]);
}
inline int64_t group_index(const RegionMarch& R, const Index3& c) {
    return ((c[0] - R.clo[0]) >> kGroupShift) + R.gstride[1] * ((c[1] - R.clo[1]) >> kGroupShift) +
           R.gstride[2] * ((c[2] - R.clo[2]) >> kGroupShift);
}

// The ray is in transparent cube c at t, inside a group of transparent cubes: moves it
// to the cube after the group's exit plane, as the cube-by-cube march would get there
// (each axis's planes crossed in t order; planes at equal t are crossed together, which
// the march does by zero-length steps). False, changing nothing, where the exit is not
// before b and cut1 or leaves the cubes: the march then steps as usual.
inline bool skip_group(const Ray& ray, double b, const RegionMarch& R, const int* step, Index3& c,
                       double* tn, double& t, Crossings& count) {
    Index3 edge;  // last cube of the group along each axis, in the ray's direction
    double tx = INFINITY;
    int mx = -1;
    for (int k = 0; k < 3; ++k) {
        if (step[k] == 0) continue;
        const int64_t g0 = R.clo[k] + (((c[k] - R.clo[k]) >> kGroupShift) << kGroupShift);
        edge[k] = step[k] > 0 ? std::min(g0 + kGroup - 1, R.chi[k]) : g0;
        const double tk = exit_plane_t(R, ray, k, edge[k], step[k]);
        if (tk < tx) {
            tx = tk;
            mx = k;
        }
    }
    if (mx < 0 || !(tx > t && tx < b && tx < ray.cut1)) return false;
    const int64_t next = edge[mx] + step[mx];
    if (next < R.clo[mx] || next > R.chi[mx]) return false;
    uint64_t entered = 0;  // cubes entered: one per plane crossed
    for (int k = 0; k < 3; ++k) {
        if (step[k] == 0 || k == mx) continue;
        while (c[k] != edge[k] && tn[k] <= tx) {
            c[k] += step[k];
            tn[k] = exit_plane_t(R, ray, k, c[k], step[k]);
            ++entered;
        }
    }
    entered += static_cast<uint64_t>(std::abs(next - c[mx]));
    c[mx] = next;
    tn[mx] = exit_plane_t(R, ray, mx, next, step[mx]);
    // The cubes left behind (the cube now entered is counted when the march leaves it).
    count.all += entered;
    t = tx;
    return true;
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
            tn[k] = exit_plane_t(R, ray, k, c[k], 1);
        } else if (ray.d[k] < 0) {
            while (c[k] > R.clo[k] && (R.coord(k, c[k]) - o) * id <= a) --c[k];
            while (c[k] < R.chi[k] && (R.coord(k, c[k] + 1) - o) * id > a) ++c[k];
            step[k] = -1;
            tn[k] = exit_plane_t(R, ray, k, c[k], -1);
        } else {
            while (c[k] < R.chi[k] && R.coord(k, c[k] + 1) <= o) ++c[k];
            while (c[k] > R.clo[k] && R.coord(k, c[k]) > o) --c[k];
            step[k] = 0;
            tn[k] = INFINITY;
        }
    }
    int64_t base = data_index(R, c);
    int64_t cube = cube_index(R, c);
    const int64_t sx = R.stride[1], sxy = R.stride[2];
    double t = a;
    double v[8];
    // Crossings wholly inside the ray's range are shaded in batches; a cut one (at most
    // two per piece) or other shading settings take integrate_box, after the batch.
    const bool batched = SampleBatch::takes(sh);
    SampleBatch batch;
    for (;;) {
        const bool clear = bit(R.clear, cube);
        if (clear && R.group_clear && bit(R.group_clear, group_index(R, c)) &&
            skip_group(ray, b, R, step, c, tn, t, count)) {
            base = data_index(R, c);
            cube = cube_index(R, c);
            continue;
        }
        const int m = tn[0] <= tn[1] ? (tn[0] <= tn[2] ? 0 : 2) : (tn[1] <= tn[2] ? 1 : 2);
        const double te = std::min(tn[m], b);
        // Cubes outside the ray's range are stepped over, not sampled: their crossings
        // still place the samples of a cube that straddles a limit.
        if (te > t && te > ray.cut0 && t < ray.cut1 && !clear) {
            cube_corners(data + base, sx, sxy, v);
            const Vec3 lo{R.coord(0, c[0]), R.coord(1, c[1]), R.coord(2, c[2])};
            if (batched && !crosses_range(ray, t, te)) {
                batch.add_box(ray, t, te, lo, R.inv, v, sh, acc);
            } else {
                batch.flush(sh, acc);
                integrate_box(ray, t, te, lo, R.inv, v, sh, acc);
            }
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
        tn[m] = exit_plane_t(R, ray, m, c[m], step[m]);
    }
    batch.flush(sh, acc);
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

size_t transparency_words(const IndexBox& cubes) {
    const Index3 g = group_extent(cubes);
    return words(cubes.num_cells()) + words(g[0] * g[1] * g[2]);
}

void attach_transparency(RegionMarch& R, const std::vector<uint64_t>& bits) {
    const IndexBox cubes{R.clo, R.chi};
    AMRSTITCH_DCHECK(bits.size() == transparency_words(cubes));
    R.clear = bits.data();
    R.group_clear = bits.data() + words(cubes.num_cells());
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
    rc.group_clear = nullptr;
    const Index3 g = group_extent(cubes);
    rc.gstride = {1, g[0], g[0] * g[1]};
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
