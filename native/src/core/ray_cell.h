// Ray against cell geometry. Watertightness rests on two rules (DESIGN.md section 5):
//  1. An axis-aligned plane at lattice coordinate x_c (computed only through
//     Hierarchy::cell_centre) always gives t = (x_c - o[a]) * invd[a], in every code
//     path; a ray parallel to it (d[a] == 0) is inside iff o[a] is in [lo, hi).
//  2. Faces of general cells are split into triangles canonically (diagonal through the
//     face's smallest vertex id) and tested in sorted-vertex-id order with edge
//     functions computed once per edge direction (Woop, Benthin, Wald 2013 shear frame),
//     exact in sign, and ties broken by a symbolic perturbation of the ray by
//     (eps, eps^2) in the shear frame. Two cells sharing a face therefore get the same
//     inclusion decision and bit-identical t; for rays parallel to the lattice the
//     perturbation points to +x/+y/+z, matching rule 1's half-open intervals.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "core/hierarchy.h"
#include "core/index_box.h"

namespace amrstitch {

struct Ray {
    Vec3 o{0, 0, 0}, d{0, 0, 1}, invd{0, 0, 1};
    double tmin = 0.0, tmax = 0.0;
    // The pixel's ray range (RayRange in render_settings.h): samples of a cell crossing
    // are placed on the whole crossing and their slabs clipped to [cut0, cut1].
    double cut0 = -INFINITY, cut1 = INFINITY;
    // Shear frame of the watertight triangle test.
    int kx = 0, ky = 1, kz = 2;
    double sx = 0.0, sy = 0.0, sz = 1.0;
};

// Normalises d, fills invd and the shear frame.
void finish_ray(Ray& r);

// A point in the ray's shear frame: the ray is the +z axis through (0, 0).
struct Sheared {
    double x, y, z;
};

inline Sheared shear(const Ray& r, const Vec3& p) {
    const double ax = p[r.kx] - r.o[r.kx], ay = p[r.ky] - r.o[r.ky], az = p[r.kz] - r.o[r.kz];
    return {ax - r.sx * az, ay - r.sy * az, r.sz * az};
}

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

// Slab test of the box [lo, hi] (rule 1). t_in/t_out are not clipped to the ray's range.
inline bool slab(const Ray& r, const Vec3& lo, const Vec3& hi, double& t_in, double& t_out) {
    double a = -INFINITY, b = INFINITY;
    for (int k = 0; k < 3; ++k) {
        if (r.d[k] == 0.0) {
            if (r.o[k] < lo[k] || r.o[k] >= hi[k]) return false;
            continue;
        }
        const double t_lo = (lo[k] - r.o[k]) * r.invd[k];
        const double t_hi = (hi[k] - r.o[k]) * r.invd[k];
        const double e = r.d[k] > 0 ? t_lo : t_hi;
        const double x = r.d[k] > 0 ? t_hi : t_lo;
        if (e > a) a = e;
        if (x < b) b = x;
    }
    t_in = a;
    t_out = b;
    return true;
}

// A box of lattice points lo..hi (inclusive) of one level: a regular region, a hole or
// a dual cell. Its faces are unions of lattice-cube faces, and its neighbours (explicit
// cells) see those small faces. The slab test decides robust cases; where the entry or
// exit lies within rounding of a box edge or corner (two planes give nearly the same t)
// the face is chosen with the same exact edge predicates the explicit cells use, on
// the small faces around the crossing, so both sides agree bit for bit.
struct LatticeBox {
    const Hierarchy* h;
    int level;
    Index3 lo, hi;  // lattice point indices (cell indices of the level)
    Vec3 wlo, whi;  // their cell centres: h->cell_centre(level, lo / hi)
};
LatticeBox lattice_box(const Hierarchy& h, int level, const Index3& lo, const Index3& hi);

// The careful version: decides near-ties with the exact predicate.
bool lattice_box_interval_exact(const Ray& r, const LatticeBox& b, double& t_in, double& t_out);

// Entry and exit t of the box (unclipped); t_out < t_in can happen for a ray through an
// edge (kept as a chaining link). false: the ray misses. Fast path: a plain slab test
// whose answer is kept unless two planes' t are within rounding of each other.
inline bool lattice_box_interval(const Ray& r, const LatticeBox& b, double& t_in, double& t_out) {
    double e1 = -INFINITY, e2 = -INFINITY, x1 = INFINITY, x2 = INFINITY;  // best, second
    double tol = 0.0;
    for (int k = 0; k < 3; ++k) {
        if (r.d[k] == 0.0) {
            if (r.o[k] < b.wlo[k] || r.o[k] >= b.whi[k]) return false;
            continue;
        }
        const double tl = (b.wlo[k] - r.o[k]) * r.invd[k];
        const double th = (b.whi[k] - r.o[k]) * r.invd[k];
        const double e = r.d[k] > 0 ? tl : th, x = r.d[k] > 0 ? th : tl;
        if (e > e1) {
            e2 = e1;
            e1 = e;
        } else if (e > e2) {
            e2 = e;
        }
        if (x < x1) {
            x2 = x1;
            x1 = x;
        } else if (x < x2) {
            x2 = x;
        }
        const double s = std::fabs(tl) + std::fabs(th) +
                         (std::fabs(b.wlo[k]) + std::fabs(b.whi[k]) + 2 * std::fabs(r.o[k])) *
                             std::fabs(r.invd[k]);
        if (s > tol) tol = s;
    }
    tol *= 2e-10;
    if (e1 - x1 > tol) return false;  // clearly missed
    if (x1 - e1 > tol && e1 - e2 > tol && x2 - x1 > tol) {
        t_in = e1;  // clearly inside, entry and exit faces unambiguous
        t_out = x1;
        return true;
    }
    return lattice_box_interval_exact(r, b, t_in, t_out);
}

// Corner positions and vertex ids of one general (non-box) cell; corner c sits at cube
// parameters (c & 1, c >> 1 & 1, c >> 2 & 1).
struct CellGeometry {
    const Vec3* position;
    const uint32_t* vertex;
};

// The cell's faces split into triangles (rule 2), each with its corners in vertex-id
// order. It depends on the cell only, so it is built once per cell, not per ray.
// With exact faces, a face with 4 distinct corners that is not axis-aligned is also kept
// as a bilinear patch (rule 3 below); its two triangles then only decide, with the exact
// edge predicates, how often the ray crosses it.
struct CellTriangles {
    struct Tri {
        uint8_t a, b, c;  // corners sorted by vertex id
        bool odd;         // that sort was an odd permutation of the outward order
        int8_t plane;     // axis the triangle is perpendicular to, or -1
        int8_t quad;      // the bilinear face it belongs to, or -1
    };
    // A bilinear face in canonical order (rule 3): q[0] has the smallest vertex id, q[1]
    // is its neighbour with the smaller id, q[2] is opposite q[0]; the patch is
    // (1-u)(1-v) q0 + u (1-v) q1 + u v q2 + (1-u) v q3.
    struct Quad {
        uint8_t q[4];
        bool reversed;  // the canonical cycle runs against the outward order
    };
    Tri tri[12];
    Quad quad[6];
    int count = 0;
    int quads = 0;
};
// Rule 3 (exact faces): a bilinear face's hits are computed from its four corners in the
// canonical order only, so two cells sharing it get bit-identical t. The number of hits
// follows from the winding of the projected boundary around the ray (the exact edge
// signs of rule 2, so shared edges decide alike): winding +-1 gives one hit, 0 gives
// none or two (a ray through a bulge); the quadratic of the patch places them.
CellTriangles triangulate_cell(const CellGeometry& cell, bool exact_faces = false);

// One pass of a ray through a cell: [t0, t1] with cube parameters at both ends. t1 < t0
// can happen (by rounding) when the ray only grazes the cell at an edge or vertex; such
// a segment is kept, because its ends are what neighbouring segments chain to.
struct CellHit {
    double t0, t1;
    Vec3 s0, s1;
};

// Intersects the cell's 6 (triangulated) faces; writes at most 6 hits, returns how many.
int intersect_cell(const Ray& r, const CellGeometry& cell, const CellTriangles& tris, CellHit* out);

}  // namespace amrstitch
