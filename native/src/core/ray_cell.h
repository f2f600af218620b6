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

#include "core/index_box.h"

namespace amrstitch {

struct Ray {
    Vec3 o{0, 0, 0}, d{0, 0, 1}, invd{0, 0, 1};
    double tmin = 0.0, tmax = 0.0;
    // Shear frame of the watertight triangle test.
    int kx = 0, ky = 1, kz = 2;
    double sx = 0.0, sy = 0.0, sz = 1.0;
};

// Normalises d, fills invd and the shear frame.
void finish_ray(Ray& r);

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

// Corner positions and vertex ids of one general (non-box) cell; corner c sits at cube
// parameters (c & 1, c >> 1 & 1, c >> 2 & 1).
struct CellGeometry {
    const Vec3* position;
    const uint32_t* vertex;
};

// One pass of a ray through a cell: [t0, t1] with cube parameters at both ends. t1 < t0
// can happen (by rounding) when the ray only grazes the cell at an edge or vertex; such
// a segment is kept, because its ends are what neighbouring segments chain to.
struct CellHit {
    double t0, t1;
    Vec3 s0, s1;
};

// Intersects the cell's 6 (triangulated) faces; writes at most 6 hits, returns how many.
int intersect_cell(const Ray& r, const CellGeometry& cell, CellHit* out);

}  // namespace amrstitch
