#include "core/ray_cell.h"

#include <algorithm>
#include <utility>

#include "core/check.h"

namespace amrstitch {
namespace {

// The 6 cube faces as corner cycles whose right-hand normal points out of the cube.
constexpr int kFace[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                             {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};

struct Hit {
    double t;
    bool front;
    Vec3 s;
};

inline Vec3 corner_param(int c) {
    return {static_cast<double>(c & 1), static_cast<double>((c >> 1) & 1),
            static_cast<double>((c >> 2) & 1)};
}

// Edge functions of one ray against one cell, each canonical edge computed once: an
// edge is shared by two faces (or is a face diagonal), so this halves the work.
struct EdgeCache {
    const Sheared* v;
    uint64_t known = 0;
    double value[64];
    int8_t sign[64];
    inline int get(int a, int b, double& out) {
        const int k = a * 8 + b;
        if (!(known >> k & 1)) {
            sign[k] = static_cast<int8_t>(edge_sign(v[a], v[b], value[k]));
            known |= uint64_t{1} << k;
        }
        out = value[k];
        return sign[k];
    }
};

// Appends a hit when the ray crosses the triangle.
inline void triangle(const Ray& ray, const CellGeometry& cell, const Sheared* v,
                     const CellTriangles::Tri& tr, EdgeCache& edges, Hit* hits, int& n) {
    const int a = tr.a, b = tr.b, c = tr.c;
    double U, V, W;
    const int su = edges.get(b, c, U);
    if (su == 0) return;
    int sv = edges.get(a, c, V);
    V = -V;  // edge c -> a is the canonical a -> c reversed
    sv = -sv;
    if (su != sv) return;
    const int sw = edges.get(a, b, W);
    if (su != sw) return;
    const double det = U + V + W;
    if (det == 0.0 || !std::isfinite(det)) return;
    // An axis-aligned triangle uses the plane formula, like every box face (rule 1).
    double t;
    const int plane = tr.plane;
    if (plane >= 0 && ray.d[plane] != 0.0) {
        t = (cell.position[a][plane] - ray.o[plane]) * ray.invd[plane];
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
    const double outward_det = tr.odd ? -det : det;
    h.front = outward_det < 0;
    for (int k = 0; k < 3; ++k) h.s[k] = ba * pa[k] + bb * pb[k] + bc * pc[k];
}

void add_triangle(const CellGeometry& cell, int p, int q, int r, CellTriangles& out) {
    const uint32_t* id = cell.vertex;
    if (id[p] == id[q] || id[q] == id[r] || id[p] == id[r]) return;  // degenerate
    // Sort by vertex id; track the permutation's parity.
    int a = p, b = q, c = r;
    bool odd = false;
    if (id[a] > id[b]) std::swap(a, b), odd = !odd;
    if (id[b] > id[c]) std::swap(b, c), odd = !odd;
    if (id[a] > id[b]) std::swap(a, b), odd = !odd;
    const Vec3 &A = cell.position[a], &B = cell.position[b], &C = cell.position[c];
    int8_t plane = -1;
    for (int k = 0; k < 3 && plane < 0; ++k) {
        if (A[k] == B[k] && A[k] == C[k]) plane = static_cast<int8_t>(k);
    }
    out.tri[out.count++] = {static_cast<uint8_t>(a), static_cast<uint8_t>(b),
                            static_cast<uint8_t>(c), odd, plane};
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

CellTriangles triangulate_cell(const CellGeometry& cell) {
    CellTriangles out;
    for (const auto& f : kFace) {
        // Diagonal through the corner with the smallest vertex id: a choice both cells
        // sharing the face make identically.
        int m = 0;
        for (int i = 1; i < 4; ++i) {
            if (cell.vertex[f[i]] < cell.vertex[f[m]]) m = i;
        }
        const int q0 = f[m], q1 = f[(m + 1) & 3], q2 = f[(m + 2) & 3], q3 = f[(m + 3) & 3];
        add_triangle(cell, q0, q1, q2, out);
        add_triangle(cell, q0, q2, q3, out);
    }
    return out;
}

int intersect_cell(const Ray& r, const CellGeometry& cell, const CellTriangles& tris,
                   CellHit* out) {
    Sheared v[8];
    for (int i = 0; i < 8; ++i) v[i] = shear(r, cell.position[i]);
    EdgeCache edges;
    edges.v = v;
    Hit hits[12];
    int n = 0;
    AMRSTITCH_DCHECK(tris.count <= 12);
    for (int i = 0; i < tris.count; ++i) triangle(r, cell, v, tris.tri[i], edges, hits, n);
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
            AMRSTITCH_DCHECK(hits[open].t <= hits[i].t);  // paired along t
            out[count++] = {hits[open].t, hits[i].t, hits[open].s, hits[i].s};
            open = -1;
            if (count == 6) break;
        }
    }
    return count;
}

}  // namespace amrstitch

namespace amrstitch {

LatticeBox lattice_box(const Hierarchy& h, int level, const Index3& lo, const Index3& hi) {
    return {&h, level, lo, hi, h.cell_centre(level, lo), h.cell_centre(level, hi)};
}

namespace {

// Does the small lattice face on plane index p of axis a, spanning lattice points
// (i..i+1) x (j..j+1) in the other two axes, contain the (perturbed) ray?
bool small_face_claims(const Ray& r, const LatticeBox& b, int a, int64_t p, int64_t i, int64_t j) {
    const int ax1 = (a + 1) % 3, ax2 = (a + 2) % 3;
    Sheared q[4];
    const int64_t di[4] = {0, 1, 1, 0}, dj[4] = {0, 0, 1, 1};
    for (int k = 0; k < 4; ++k) {
        Index3 idx;
        idx[a] = p;
        idx[ax1] = i + di[k];
        idx[ax2] = j + dj[k];
        q[k] = shear(r, b.h->cell_centre(b.level, idx));
    }
    double v;
    const int s0 = edge_sign(q[0], q[1], v);
    if (s0 == 0) return false;
    for (int k = 1; k < 4; ++k) {
        if (edge_sign(q[k], q[(k + 1) & 3], v) != s0) return false;
    }
    return true;
}

// Among the candidate axes (planes `plane[a]`), the one whose face the ray crosses
// according to the exact predicate, or -1.
int resolve_face(const Ray& r, const LatticeBox& b, const bool* candidate, const double* t,
                 const int64_t* plane) {
    const Vec3& dx = b.h->level(b.level).dx;
    for (int a = 0; a < 3; ++a) {
        if (!candidate[a]) continue;
        const int ax[2] = {(a + 1) % 3, (a + 2) % 3};
        int64_t c[2];
        for (int m = 0; m < 2; ++m) {
            const int k = ax[m];
            const double x = r.o[k] + t[a] * r.d[k];
            const double f = std::floor((x - b.wlo[k]) / dx[k]);
            const double n = static_cast<double>(b.hi[k] - b.lo[k] - 1);
            c[m] = b.lo[k] + static_cast<int64_t>(f < 0 ? 0 : (f > n ? n : f));
        }
        for (int64_t i = c[0] - 1; i <= c[0] + 1; ++i) {
            if (i < b.lo[ax[0]] || i > b.hi[ax[0]] - 1) continue;
            for (int64_t j = c[1] - 1; j <= c[1] + 1; ++j) {
                if (j < b.lo[ax[1]] || j > b.hi[ax[1]] - 1) continue;
                if (small_face_claims(r, b, a, plane[a], i, j)) return a;
            }
        }
    }
    return -1;
}

inline bool near(double x, double sx, double y, double sy) {
    return std::fabs(x - y) <= 1e-10 * (sx + sy);
}

}  // namespace

bool lattice_box_interval_exact(const Ray& r, const LatticeBox& b, double& t_in, double& t_out) {
    double te[3], tx[3], se[3], sx[3];
    int64_t pe[3], px[3];
    bool active[3];
    t_in = -INFINITY;
    t_out = INFINITY;
    int a_in = -1, a_out = -1;
    for (int k = 0; k < 3; ++k) {
        active[k] = r.d[k] != 0.0;
        if (!active[k]) {
            if (r.o[k] < b.wlo[k] || r.o[k] >= b.whi[k]) return false;
            continue;
        }
        const bool pos = r.d[k] > 0;
        const double ce = pos ? b.wlo[k] : b.whi[k], cx = pos ? b.whi[k] : b.wlo[k];
        pe[k] = pos ? b.lo[k] : b.hi[k];
        px[k] = pos ? b.hi[k] : b.lo[k];
        te[k] = (ce - r.o[k]) * r.invd[k];
        tx[k] = (cx - r.o[k]) * r.invd[k];
        // Size of rounding in t for this plane, generously.
        se[k] = std::fabs(te[k]) + (std::fabs(ce) + std::fabs(r.o[k])) * std::fabs(r.invd[k]);
        sx[k] = std::fabs(tx[k]) + (std::fabs(cx) + std::fabs(r.o[k])) * std::fabs(r.invd[k]);
        if (te[k] > t_in) t_in = te[k], a_in = k;
        if (tx[k] < t_out) t_out = tx[k], a_out = k;
    }
    if (a_in < 0) return false;  // cannot happen: d has a non-zero component
    if (t_in >= t_out && !near(t_in, se[a_in], t_out, sx[a_out])) return false;
    // The ray passes near a box edge or corner when two planes give nearly the same t
    // (entry against entry, exit against exit, or entry against exit for a grazing
    // ray): then the face is decided with the exact predicate.
    const bool grazing = near(t_in, se[a_in], t_out, sx[a_out]) || t_in >= t_out;
    bool cand[3] = {false, false, false};
    int n = 0;
    for (int k = 0; k < 3; ++k) {
        cand[k] = active[k] && near(te[k], se[k], t_in, se[a_in]);
        n += cand[k] ? 1 : 0;
    }
    if (n > 1 || grazing) {
        const int a = resolve_face(r, b, cand, te, pe);
        if (a < 0) return false;
        t_in = te[a];
    }
    n = 0;
    for (int k = 0; k < 3; ++k) {
        cand[k] = active[k] && near(tx[k], sx[k], t_out, sx[a_out]);
        n += cand[k] ? 1 : 0;
    }
    if (n > 1 || grazing) {
        const int a = resolve_face(r, b, cand, tx, px);
        if (a < 0) return false;
        t_out = tx[a];
    }
    return true;
}

}  // namespace amrstitch
