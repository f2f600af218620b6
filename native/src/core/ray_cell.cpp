#include "core/ray_cell.h"

#include <algorithm>
#include <utility>

namespace amrstitch {
namespace {

// The 6 cube faces as corner cycles whose right-hand normal points out of the cube.
constexpr int kFace[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                             {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};

struct Sheared {
    double x, y, z;
};

// Sign of the 2x2 determinant a.x * b.y - a.y * b.x, exact: the plain products decide
// unless the difference is close to rounding, then Kahan's FMA form (error below 1.5 ulp
// of the result, so its sign is the true sign).
inline double cross2(const Sheared& a, const Sheared& b) {
    const double p = a.x * b.y, q = a.y * b.x;
    const double e = p - q;
    if (std::fabs(e) > 1e-14 * (std::fabs(p) + std::fabs(q))) return e;
    const double w = b.x * a.y;
    const double err = std::fma(-b.x, a.y, w);
    const double f = std::fma(a.x, b.y, -w);
    return f + err;
}

// Edge function of the canonical edge a -> b (a has the smaller vertex id) and its sign
// under the perturbation of the ray by (eps, eps^2): when the value is exactly 0, the
// perturbed value is cross(b - a, delta) = (b.x - a.x) eps^2 - (b.y - a.y) eps.
inline int edge_sign(const Sheared& a, const Sheared& b, double& value) {
    value = cross2(a, b);
    if (value > 0) return 1;
    if (value < 0) return -1;
    const double dy = b.y - a.y, dx = b.x - a.x;
    if (dy != 0) return dy > 0 ? -1 : 1;
    if (dx != 0) return dx > 0 ? 1 : -1;
    return 0;  // edge collapsed to a point in the projection: the triangle is edge-on
}

struct Hit {
    double t;
    bool front;
    Vec3 s;
};

inline Vec3 corner_param(int c) {
    return {static_cast<double>(c & 1), static_cast<double>((c >> 1) & 1),
            static_cast<double>((c >> 2) & 1)};
}

// Triangle (p, q, r) of corners, outward oriented. Appends a hit when the ray crosses it.
inline void triangle(const Ray& ray, const CellGeometry& cell, const Sheared* v, int p, int q,
                     int r, Hit* hits, int& n) {
    const uint32_t* id = cell.vertex;
    if (id[p] == id[q] || id[q] == id[r] || id[p] == id[r]) return;  // degenerate
    // Sort by vertex id; track the permutation's parity.
    int a = p, b = q, c = r;
    bool odd = false;
    if (id[a] > id[b]) std::swap(a, b), odd = !odd;
    if (id[b] > id[c]) std::swap(b, c), odd = !odd;
    if (id[a] > id[b]) std::swap(a, b), odd = !odd;
    double U, V, W;
    const int su = edge_sign(v[b], v[c], U);
    int sv = edge_sign(v[a], v[c], V);
    V = -V;  // edge c -> a is the canonical a -> c reversed
    sv = -sv;
    const int sw = edge_sign(v[a], v[b], W);
    if (su == 0 || su != sv || su != sw) return;
    const double det = U + V + W;
    if (det == 0.0 || !std::isfinite(det)) return;
    // An axis-aligned triangle uses the plane formula, like every box face (rule 1).
    double t;
    const Vec3 &A = cell.position[a], &B = cell.position[b], &C = cell.position[c];
    int plane = -1;
    for (int k = 0; k < 3; ++k) {
        if (A[k] == B[k] && A[k] == C[k] && ray.d[k] != 0.0) {
            plane = k;
            break;
        }
    }
    if (plane >= 0) {
        t = (A[plane] - ray.o[plane]) * ray.invd[plane];
    } else {
        t = (U * v[a].z + V * v[b].z + W * v[c].z) / det;
    }
    const double inv = 1.0 / det;
    const double ba = U * inv, bb = V * inv, bc = W * inv;
    const Vec3 pa = corner_param(a), pb = corner_param(b), pc = corner_param(c);
    Hit& h = hits[n++];
    h.t = t;
    // In the shear frame the ray runs along +z, so a triangle whose outward orientation
    // has negative projected area faces the ray: entry.
    const double outward_det = odd ? -det : det;
    h.front = outward_det < 0;
    for (int k = 0; k < 3; ++k) h.s[k] = ba * pa[k] + bb * pb[k] + bc * pc[k];
}

}  // namespace

void finish_ray(Ray& r) {
    const double len = std::sqrt(r.d[0] * r.d[0] + r.d[1] * r.d[1] + r.d[2] * r.d[2]);
    for (int k = 0; k < 3; ++k) {
        r.d[k] /= len;
        r.invd[k] = 1.0 / r.d[k];
    }
    int kz = 0;
    if (std::fabs(r.d[1]) > std::fabs(r.d[kz])) kz = 1;
    if (std::fabs(r.d[2]) > std::fabs(r.d[kz])) kz = 2;
    int kx = (kz + 1) % 3, ky = (kx + 1) % 3;
    if (r.d[kz] < 0) std::swap(kx, ky);  // keep the frame right-handed
    r.kx = kx;
    r.ky = ky;
    r.kz = kz;
    r.sx = r.d[kx] / r.d[kz];
    r.sy = r.d[ky] / r.d[kz];
    r.sz = 1.0 / r.d[kz];
}

int intersect_cell(const Ray& r, const CellGeometry& cell, CellHit* out) {
    Sheared v[8];
    for (int i = 0; i < 8; ++i) {
        const Vec3& p = cell.position[i];
        const double ax = p[r.kx] - r.o[r.kx], ay = p[r.ky] - r.o[r.ky],
                     az = p[r.kz] - r.o[r.kz];
        v[i] = {ax - r.sx * az, ay - r.sy * az, r.sz * az};
    }
    Hit hits[12];
    int n = 0;
    for (const auto& f : kFace) {
        // Diagonal through the corner with the smallest vertex id: a choice both cells
        // sharing the face make identically.
        int m = 0;
        for (int i = 1; i < 4; ++i) {
            if (cell.vertex[f[i]] < cell.vertex[f[m]]) m = i;
        }
        const int q0 = f[m], q1 = f[(m + 1) & 3], q2 = f[(m + 2) & 3], q3 = f[(m + 3) & 3];
        triangle(r, cell, v, q0, q1, q2, hits, n);
        triangle(r, cell, v, q0, q2, q3, hits, n);
    }
    if (n < 2) return 0;
    int fronts = 0;
    for (int i = 0; i < n; ++i) fronts += hits[i].front ? 1 : 0;
    if (n == 2 && fronts == 1) {
        // The common case: keep the pair even if rounding inverted it (grazing rays).
        const Hit& f = hits[0].front ? hits[0] : hits[1];
        const Hit& b = hits[0].front ? hits[1] : hits[0];
        out[0] = {f.t, b.t, f.s, b.s};
        return 1;
    }
    // Non-convex cells (triangulated bilinear faces): pair entries with exits along t.
    std::sort(hits, hits + n, [](const Hit& x, const Hit& y) {
        return x.t < y.t || (x.t == y.t && x.front && !y.front);
    });
    int count = 0;
    int open = -1;
    for (int i = 0; i < n; ++i) {
        if (hits[i].front) {
            if (open < 0) open = i;
        } else if (open >= 0) {
            out[count++] = {hits[open].t, hits[i].t, hits[open].s, hits[i].s};
            open = -1;
            if (count == 6) break;
        }
    }
    return count;
}

}  // namespace amrstitch
