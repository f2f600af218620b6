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

void add_triangle(const CellGeometry& cell, int p, int q, int r, int quad, CellTriangles& out) {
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
    out.tri[out.count++] = {
        static_cast<uint8_t>(a),  static_cast<uint8_t>(b), static_cast<uint8_t>(c), odd, plane,
        static_cast<int8_t>(quad)};
}

// Does face f (outward corner cycle) need the bilinear patch: 4 distinct corners, not
// all on one axis-aligned plane (those are flat, and rule 1 gives their t)?
bool curved_face(const CellGeometry& cell, const int* f) {
    const uint32_t* id = cell.vertex;
    for (int i = 0; i < 4; ++i) {
        for (int j = i + 1; j < 4; ++j) {
            if (id[f[i]] == id[f[j]]) return false;
        }
    }
    for (int k = 0; k < 3; ++k) {
        const double x = cell.position[f[0]][k];
        if (cell.position[f[1]][k] == x && cell.position[f[2]][k] == x &&
            cell.position[f[3]][k] == x) {
            return false;
        }
    }
    return true;
}

// One root u of the patch's quadratic: where on the patch, how far inside.
struct PatchRoot {
    double u, v, t, margin;  // margin: min(u, 1 - u, v, 1 - v), < 0 outside
    double jac;              // projected Jacobian d/du x d/dv (canonical orientation)
    bool ok;
};

// Does the ray (the origin of the sheared frame) pass outside the bounding box of the n
// sheared points by more than kHullMargin of their extent `scale` (max |x|, |y|)? The
// margin is 125x what the patches' tolerance (kNear in parameters, at most 8e-6 scale in
// position) can reach, and the triangles' predicates are exact, so whatever this rejects
// the full test would have rejected too: faces sharing an edge still decide alike.
constexpr double kHullMargin = 1e-3;
inline bool hull_misses(const Sheared* p, int n, double scale) {
    double lox = p[0].x, hix = p[0].x, loy = p[0].y, hiy = p[0].y;
    for (int i = 1; i < n; ++i) {
        lox = std::min(lox, p[i].x);
        hix = std::max(hix, p[i].x);
        loy = std::min(loy, p[i].y);
        hiy = std::max(hiy, p[i].y);
    }
    const double m = kHullMargin * scale;
    return lox > m || hix < -m || loy > m || hiy < -m;
}

// The patch point whose projection is the ray (the origin of the shear frame) on the
// patch line at parameter u (from q0 q1 to q3 q2).
PatchRoot patch_point(const Sheared* p, double u, double scale) {
    PatchRoot r{u, 0, 0, -INFINITY, 0, false};
    if (!std::isfinite(u)) return r;
    const double e0x = p[0].x + u * (p[1].x - p[0].x), e0y = p[0].y + u * (p[1].y - p[0].y);
    const double e1x = p[3].x + u * (p[2].x - p[3].x), e1y = p[3].y + u * (p[2].y - p[3].y);
    const double bx = e1x - e0x, by = e1y - e0y;
    const double bb = bx * bx + by * by;
    // A patch line that projects to (nearly) a point: the ray runs along the patch.
    if (!(bb > 1e-24 * scale * scale)) return r;
    const double v = -(e0x * bx + e0y * by) / bb;
    r.v = v;
    const double iu = 1 - u, iv = 1 - v;
    r.t = iu * iv * p[0].z + u * iv * p[1].z + u * v * p[2].z + iu * v * p[3].z;
    r.margin = std::min(std::min(u, 1 - u), std::min(v, 1 - v));
    const double dux = iv * (p[1].x - p[0].x) + v * (p[2].x - p[3].x);
    const double duy = iv * (p[1].y - p[0].y) + v * (p[2].y - p[3].y);
    r.jac = dux * by - duy * bx;
    r.ok = std::isfinite(r.t);
    return r;
}

// Does the (perturbed) ray meet the patch at this root: +1 yes, -1 no, 0 undecided.
// Clearly inside or outside [0, 1]^2 the margin says it. Within `edge` of a boundary
// edge, the root moves across that edge as the ray moves across the edge's line, so the
// ray's side of the edge (the exact, perturbed edge sign that every face sharing the
// edge uses) decides: the root counts when the ray is on the side where the patch
// continues from the edge (the projected tangent pointing into the patch).
int root_side(const Sheared* p, const uint32_t* id, const CellTriangles::Quad& q, EdgeCache& edges,
              const PatchRoot& root, double edge) {
    if (!root.ok) return 0;
    if (root.margin > edge) return 1;
    if (root.margin < -edge) return -1;
    const double u = std::min(1.0, std::max(0.0, root.u));
    const double w = std::min(1.0, std::max(0.0, root.v));
    // Edges as (from, to, distance of the root from the edge, tangent into the patch).
    const double du[2] = {(1 - w) * (p[1].x - p[0].x) + w * (p[2].x - p[3].x),
                          (1 - w) * (p[1].y - p[0].y) + w * (p[2].y - p[3].y)};
    const double dv[2] = {(1 - u) * (p[3].x - p[0].x) + u * (p[2].x - p[1].x),
                          (1 - u) * (p[3].y - p[0].y) + u * (p[2].y - p[1].y)};
    struct Edge {
        int a, b;
        double dist, tx, ty;
    };
    const Edge e[4] = {{0, 1, root.v, dv[0], dv[1]},
                       {3, 2, 1 - root.v, -dv[0], -dv[1]},
                       {0, 3, root.u, du[0], du[1]},
                       {1, 2, 1 - root.u, -du[0], -du[1]}};
    for (const Edge& k : e) {
        if (std::fabs(k.dist) > edge) continue;
        int a = k.a, b = k.b;
        if (id[q.q[a]] > id[q.q[b]]) std::swap(a, b);  // the edge's canonical direction
        double value;
        const int ray_side = edges.get(q.q[a], q.q[b], value);
        const double ex = p[b].x - p[a].x, ey = p[b].y - p[a].y;
        const double patch = ex * k.ty - ey * k.tx;
        if (ray_side == 0 ||
            !(std::fabs(patch) > 1e-12 * (std::fabs(ex * k.ty) + std::fabs(ey * k.tx))))
            return 0;
        if ((patch > 0) != (ray_side > 0)) return -1;
    }
    return 1;
}

// The hits of the ray with one bilinear face. `winding` is the exact winding number of
// the face's projected boundary around the ray, +1 when it faces the ray (entry).
void bilinear_face(const Sheared* v, const uint32_t* id, EdgeCache& edges,
                   const CellTriangles::Quad& q, const Hit* tri_hits, int tri_count, Hit* hits,
                   int& n) {
    int winding = 0;
    for (int i = 0; i < tri_count; ++i) winding += tri_hits[i].front ? 1 : -1;
    // Where the ray runs along the patch (in one of its ruled lines, or edge-on) the
    // quadratic is ill-posed: the triangles that the exact predicates chose give the
    // hits there. Where a root lies within rounding of the patch's boundary (its
    // straight edges, shared with the neighbour faces) the quadratic still places it,
    // and whether it counts is a tie that the edge's exact sign breaks (root_side), so
    // the neighbour faces across that edge decide alike. The triangles' own t is never
    // used for such a root: for a ray nearly parallel to the patch, or in the plane of
    // one of its triangles, it can lie cells away from the patch.
    auto use_triangles = [&]() {
        for (int i = 0; i < tri_count; ++i) hits[n++] = tri_hits[i];
    };
    constexpr double kEdge = 1e-9;
    // A root this far outside [0, 1]^2 is not rounding of a boundary crossing.
    constexpr double kNear = 1e-6;
    const Sheared p[4] = {v[q.q[0]], v[q.q[1]], v[q.q[2]], v[q.q[3]]};
    double scale = 0;
    for (const Sheared& c : p) scale = std::max(scale, std::max(std::fabs(c.x), std::fabs(c.y)));
    // The patch lies in its corners' convex hull; a ray clearly outside it (no triangle
    // hit either) has no root that root_side could count (hull_misses).
    if (tri_count == 0 && hull_misses(p, 4, scale)) return;
    // f(u) = cross(e0(u), e1(u) - e0(u)): its values at u = 0 and 1 are the edge
    // functions of the edges q0 q3 and q1 q2, so compute those directly.
    const double f0 = cross2(p[0], p[3]), f1 = cross2(p[1], p[2]);
    const double a1x = p[1].x - p[0].x, a1y = p[1].y - p[0].y;
    const double b1x = (p[2].x - p[1].x) - (p[3].x - p[0].x);
    const double b1y = (p[2].y - p[1].y) - (p[3].y - p[0].y);
    const double c2 = a1x * b1y - a1y * b1x;
    const double c0 = f0, c1 = f1 - f0 - c2;
    PatchRoot r[2];
    int nr = 0;
    if (std::fabs(c2) <= 1e-12 * (std::fabs(c1) + std::fabs(c0))) {
        if (c1 != 0) r[nr++] = patch_point(p, -c0 / c1, scale);
    } else {
        double disc = c1 * c1 - 4 * c2 * c0;
        // No real root: the ray misses the patch, unless the exact winding says it
        // crosses (then the discriminant is 0 up to rounding).
        if (disc < 0 && winding == 0) return;
        disc = std::max(0.0, disc);
        const double h = -0.5 * (c1 + std::copysign(std::sqrt(disc), c1));
        r[nr++] = patch_point(p, h / c2, scale);
        if (h != 0) r[nr++] = patch_point(p, c0 / h, scale);
    }
    auto add = [&](const PatchRoot& root, bool front) {
        const double u = std::min(1.0, std::max(0.0, root.u));
        const double w = std::min(1.0, std::max(0.0, root.v));
        const double wt[4] = {(1 - u) * (1 - w), u * (1 - w), u * w, (1 - u) * w};
        Hit& h = hits[n++];
        h.t = root.t;
        h.front = front;
        h.s = {0, 0, 0};
        for (int i = 0; i < 4; ++i) {
            const Vec3 c = corner_param(q.q[i]);
            for (int k = 0; k < 3; ++k) h.s[k] += wt[i] * c[k];
        }
    };
    // Two hits have opposite orientations; the clearer Jacobian decides which one faces
    // the ray.
    auto add_both = [&]() {
        const int k = std::fabs(r[0].jac) >= std::fabs(r[1].jac) ? 0 : 1;
        const double jac_out = q.reversed ? -r[k].jac : r[k].jac;
        add(r[k], jac_out < 0);
        add(r[1 - k], !(jac_out < 0));
    };
    int side[2] = {0, 0};
    int count = 0;
    bool decided = nr > 0;
    for (int i = 0; i < nr; ++i) {
        side[i] = root_side(p, id, q, edges, r[i], kEdge);
        decided = decided && side[i] != 0;
        count += side[i] > 0 ? 1 : 0;
    }
    // The count must have the winding's parity (a crossing per sheet over the ray);
    // where rounding breaks that, the older rules below decide.
    if (decided && (count & 1) == (winding & 1)) {
        if (count == 1) {
            add(side[0] > 0 ? r[0] : r[1], winding > 0);
            return;
        }
        if (count == 2) add_both();
        return;
    }
    if (winding != 0) {
        // Exactly one hit; the root that lies inside (rounding may put it just outside).
        int best = -1;
        for (int i = 0; i < nr; ++i) {
            if (r[i].ok && (best < 0 || r[i].margin > r[best].margin)) best = i;
        }
        if (best >= 0 && r[best].margin > -kNear) {
            add(r[best], winding > 0);
        } else {
            use_triangles();
        }
        return;
    }
    // None or two: both roots inside, or neither; a root near the boundary goes with the
    // decision of the other, clearer one; when both are near it, the triangles' exact
    // count (0 or 2) decides, and the roots place the hits.
    if (nr < 2 || !r[0].ok || !r[1].ok) {
        // A (nearly) linear or ill-posed quadratic: only the triangles can count here.
        for (int i = 0; i < nr; ++i) {
            if (!r[i].ok || std::fabs(r[i].margin) <= kEdge) return use_triangles();
        }
        return;
    }
    const bool edge0 = std::fabs(r[0].margin) <= kEdge, edge1 = std::fabs(r[1].margin) <= kEdge;
    bool two;
    if (edge0 && edge1) {
        two = tri_count == 2;
    } else if (edge0 || edge1) {
        two = (edge0 ? r[1].margin : r[0].margin) > 0;
    } else {
        const bool in0 = r[0].margin > 0, in1 = r[1].margin > 0;
        two = in0 && in1;
        if (in0 != in1)
            two = std::fabs(in0 ? r[0].margin : r[1].margin) >
                  std::fabs(in0 ? r[1].margin : r[0].margin);
    }
    if (two) add_both();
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

CellTriangles triangulate_cell(const CellGeometry& cell, bool exact_faces) {
    CellTriangles out;
    for (const auto& f : kFace) {
        // Diagonal through the corner with the smallest vertex id: a choice both cells
        // sharing the face make identically.
        int m = 0;
        for (int i = 1; i < 4; ++i) {
            if (cell.vertex[f[i]] < cell.vertex[f[m]]) m = i;
        }
        const int q0 = f[m], q1 = f[(m + 1) & 3], q2 = f[(m + 2) & 3], q3 = f[(m + 3) & 3];
        int quad = -1;
        if (exact_faces && curved_face(cell, f)) {
            // Canonical order (rule 3): from the smallest id towards its smaller neighbour.
            CellTriangles::Quad& qd = out.quad[out.quads];
            qd.reversed = cell.vertex[q3] < cell.vertex[q1];
            const int q[4] = {q0, qd.reversed ? q3 : q1, q2, qd.reversed ? q1 : q3};
            for (int i = 0; i < 4; ++i) qd.q[i] = static_cast<uint8_t>(q[i]);
            quad = out.quads++;
        }
        add_triangle(cell, q0, q1, q2, quad, out);
        add_triangle(cell, q0, q2, q3, quad, out);
    }
    return out;
}

int intersect_cell(const Ray& r, const CellGeometry& cell, const CellTriangles& tris,
                   CellHit* out) {
    Sheared v[8];
    double scale = 0;
    for (int i = 0; i < 8; ++i) {
        v[i] = shear(r, cell.position[i]);
        scale = std::max(scale, std::max(std::fabs(v[i].x), std::fabs(v[i].y)));
    }
    // The cell (trilinear, so a convex combination of its corners) lies in their convex
    // hull: a ray clearly outside it meets no face and no triangle (most rays a cell's
    // bounding box lets through).
    if (hull_misses(v, 8, scale)) return 0;
    EdgeCache edges;
    edges.v = v;
    Hit hits[12];
    int n = 0;
    AMRSTITCH_DCHECK(tris.count <= 12);
    Hit tri_hits[6][2];
    int tri_count[6] = {0, 0, 0, 0, 0, 0};
    for (int i = 0; i < tris.count; ++i) {
        const CellTriangles::Tri& tr = tris.tri[i];
        if (tr.quad < 0) {
            triangle(r, cell, v, tr, edges, hits, n);
            continue;
        }
        // A bilinear face's triangles count its crossings (rule 3).
        triangle(r, cell, v, tr, edges, tri_hits[tr.quad], tri_count[tr.quad]);
    }
    for (int q = 0; q < tris.quads; ++q) {
        bilinear_face(v, cell.vertex, edges, tris.quad[q], tri_hits[q], tri_count[q], hits, n);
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
    // Non-convex cells, or a ray through an edge or vertex that several of the cell's
    // faces share: pair entries with exits along t.
    std::sort(hits, hits + n, [](const Hit& x, const Hit& y) {
        return x.t < y.t || (x.t == y.t && x.front && !y.front);
    });
    // At a shared edge each face computes the crossing's t its own way, so an exit and
    // the entry that belongs before it can come out inverted by rounding: put the entry
    // first, so the pair becomes a zero-length link (kept for chaining) instead of
    // losing the cell's later piece.
    for (bool swapped = true; swapped;) {
        swapped = false;
        for (int i = 0; i + 1 < n; ++i) {
            if (!hits[i].front && hits[i + 1].front &&
                hits[i + 1].t - hits[i].t <= 1e-13 * (1.0 + std::fabs(hits[i].t))) {
                std::swap(hits[i], hits[i + 1]);
                swapped = true;
            }
        }
    }
    int count = 0;
    int open = -1;
    for (int i = 0; i < n; ++i) {
        if (hits[i].front) {
            if (open < 0) open = i;
        } else if (open >= 0) {
            // Paired along t, up to the rounding swap above.
            AMRSTITCH_DCHECK(hits[open].t <= hits[i].t + 1e-13 * (1.0 + std::fabs(hits[i].t)));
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
