// The trilinear map of a lattice cube (possibly collapsed): position and value as
// functions of the cube parameters (u, v, w) in [0, 1]^3. Corner c sits at parameters
// (c & 1, (c >> 1) & 1, (c >> 2) & 1).
#pragma once

#include <array>
#include <cmath>
#include <limits>

#include "core/index_box.h"

namespace amrstitch {

struct Mat3 {
    std::array<Vec3, 3> col;  // col[a] = d position / d param a
    double det() const {
        const Vec3 &a = col[0], &b = col[1], &c = col[2];
        return a[0] * (b[1] * c[2] - b[2] * c[1]) - b[0] * (a[1] * c[2] - a[2] * c[1]) +
               c[0] * (a[1] * b[2] - a[2] * b[1]);
    }
};

inline std::array<double, 8> trilinear_weights(const Vec3& t) {
    const double u = t[0], v = t[1], w = t[2];
    const double iu = 1 - u, iv = 1 - v, iw = 1 - w;
    return {iu * iv * iw, u * iv * iw, iu * v * iw, u * v * iw,
            iu * iv * w,  u * iv * w,  iu * v * w,  u * v * w};
}

inline double trilinear_value(const std::array<double, 8>& value, const Vec3& t) {
    const auto wgt = trilinear_weights(t);
    double s = 0;
    for (int c = 0; c < 8; ++c) s += wgt[c] * value[c];
    return s;
}

inline Vec3 trilinear_position(const std::array<Vec3, 8>& pos, const Vec3& t) {
    const auto wgt = trilinear_weights(t);
    Vec3 p{0, 0, 0};
    for (int c = 0; c < 8; ++c)
        for (int a = 0; a < 3; ++a) p[a] += wgt[c] * pos[c][a];
    return p;
}

inline Mat3 trilinear_jacobian(const std::array<Vec3, 8>& pos, const Vec3& t) {
    Mat3 j{};
    for (int c = 0; c < 8; ++c) {
        const double bu = (c & 1) ? t[0] : 1 - t[0];
        const double bv = (c & 2) ? t[1] : 1 - t[1];
        const double bw = (c & 4) ? t[2] : 1 - t[2];
        const double su = (c & 1) ? 1 : -1, sv = (c & 2) ? 1 : -1, sw = (c & 4) ? 1 : -1;
        const double d[3] = {su * bv * bw, sv * bu * bw, sw * bu * bv};
        for (int a = 0; a < 3; ++a)
            for (int x = 0; x < 3; ++x) j.col[a][x] += d[a] * pos[c][x];
    }
    return j;
}

// Newton's method for the parameters t with position(t) == p, starting from `t`.
// Returns false when it does not converge (p far outside, or a singular Jacobian).
// The result may lie outside [0, 1]^3: that says p is outside the cell.
inline bool invert_trilinear(const std::array<Vec3, 8>& pos, const Vec3& p, Vec3& t,
                             int max_iterations = 40) {
    double scale = 0;
    for (int c = 1; c < 8; ++c)
        for (int a = 0; a < 3; ++a) scale = std::max(scale, std::abs(pos[c][a] - pos[0][a]));
    if (!(scale > 0)) return false;
    for (int it = 0; it < max_iterations; ++it) {
        const Vec3 x = trilinear_position(pos, t);
        const Vec3 r{p[0] - x[0], p[1] - x[1], p[2] - x[2]};
        const Mat3 j = trilinear_jacobian(pos, t);
        const double det = j.det();
        if (!(std::abs(det) > 1e-300)) return false;
        // Cramer's rule: solve J * dt = r.
        Vec3 dt;
        for (int a = 0; a < 3; ++a) {
            Mat3 m = j;
            m.col[a] = r;
            dt[a] = m.det() / det;
        }
        double step = 0;
        for (int a = 0; a < 3; ++a) {
            // Damp wild steps: parameters far outside the cube mean "outside" anyway.
            const double d = std::max(-2.0, std::min(2.0, dt[a]));
            t[a] += d;
            step = std::max(step, std::abs(d));
        }
        if (step < 1e-13) return true;
    }
    const Vec3 x = trilinear_position(pos, t);
    double err = 0;
    for (int a = 0; a < 3; ++a) err = std::max(err, std::abs(x[a] - p[a]));
    return err <= 1e-11 * scale;
}

// Point location in one cell: Newton from the best of a coarse grid of starting
// parameters, so strongly deformed (collapsed) cells are handled too. True when p lies in
// the cell (parameters within [-tol, 1 + tol]); t then holds them.
inline bool locate_in_cell(const std::array<Vec3, 8>& pos, const Vec3& p, Vec3& t,
                           double tol = 1e-10) {
    // Cheap rejection: the cell lies inside the bounding box of its corners.
    for (int a = 0; a < 3; ++a) {
        double lo = pos[0][a], hi = pos[0][a];
        for (const Vec3& c : pos) {
            lo = std::min(lo, c[a]);
            hi = std::max(hi, c[a]);
        }
        const double slack = tol * (hi - lo);
        if (p[a] < lo - slack || p[a] > hi + slack) return false;
    }
    double best = std::numeric_limits<double>::infinity();
    // Interior starting points only: a collapsed cube's Jacobian vanishes on its boundary.
    constexpr int kGrid = 5;
    for (int k = 0; k < kGrid; ++k)
        for (int j = 0; j < kGrid; ++j)
            for (int i = 0; i < kGrid; ++i) {
                const Vec3 g{(i + 0.5) / kGrid, (j + 0.5) / kGrid, (k + 0.5) / kGrid};
                const Vec3 x = trilinear_position(pos, g);
                const double d = (x[0] - p[0]) * (x[0] - p[0]) + (x[1] - p[1]) * (x[1] - p[1]) +
                                 (x[2] - p[2]) * (x[2] - p[2]);
                if (d < best) {
                    best = d;
                    t = g;
                }
            }
    if (!invert_trilinear(pos, p, t)) {
        t = {0.5, 0.5, 0.5};
        if (!invert_trilinear(pos, p, t)) return false;
    }
    for (int a = 0; a < 3; ++a) {
        if (!(t[a] >= -tol && t[a] <= 1 + tol)) return false;
    }
    return true;
}

}  // namespace amrstitch
