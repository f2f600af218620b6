// Riemann sums along one segment inside one cell (paper equations 5 to 8): midpoint
// samples, samples_per_cell of them per cell crossing, values interpolated trilinearly in
// the cell's cube parameters, then the transfer function and the level transform.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/check.h"
#include "core/preintegration.h"
#include "core/ray_cell.h"
#include "core/segment.h"
#include "core/transfer_function.h"

namespace amrstitch {

// How cube parameters along a ray are found inside a general cell.
enum class Mapping : uint8_t {
    Linear = 0,  // the paper: interpolate (u, v, w) linearly between entry and exit
    Exact = 1,   // invert the trilinear map x(u, v, w) at each sample (Newton)
};

struct Shading {
    const TransferFunction* tf = nullptr;
    LevelStyle style;
    bool plain_style = true;  // style is identity: skip the level transform
    int samples = 2;
    Mapping mapping = Mapping::Linear;
    double inv_unit = 1.0;  // 1 / tf->unit(): ds in units of the opacity's slab
    // Set: each crossing is `samples` pre-integrated pieces (preintegration.h) instead of
    // `samples` Riemann-sum samples.
    const PreintegratedTable* pre = nullptr;

    // Every sample of a cell with these 8 corner values is transparent: a NaN corner
    // makes every interpolated value NaN ("no data"), a level opacity weight of 0 or a
    // value range where the table's alpha is 0 leave alpha 0. Skipping is exact.
    inline bool skip(const double* v) const {
        if (style.opacity == 0.0) return true;
        double lo = v[0], hi = v[0];
        for (int k = 1; k < 8; ++k) {
            lo = v[k] < lo ? v[k] : lo;
            hi = v[k] > hi ? v[k] : hi;
        }
        for (int k = 0; k < 8; ++k) {
            if (std::isnan(v[k])) return true;
        }
        return tf->transparent(lo, hi);
    }

    inline void shade(double value, double c[4]) const {
        tf->lookup(value, c);
        if (!plain_style) TransferFunction::apply_level(style, c);
    }
};

// v: the 8 corner values, indexed v[0] .. v[7] (a pointer, or a view of one lane of a
// batch, sample_batch.cpp).
template <typename Values>
inline double trilinear(const Values& v, double u, double w1, double w2) {
    const double a = v[0] + u * (v[1] - v[0]);
    const double b = v[2] + u * (v[3] - v[2]);
    const double c = v[4] + u * (v[5] - v[4]);
    const double d = v[6] + u * (v[7] - v[6]);
    const double e = a + w1 * (b - a);
    const double f = c + w1 * (d - c);
    return e + w2 * (f - e);
}

// Length of sample i's slab (of n over [ta, tb], each ds long) inside the ray's range
// [r.cut0, r.cut1]: ds itself where the slab lies wholly inside (so a cut changes only
// the slab it passes through), <= 0 where it lies outside.
inline double slab_in_range(const Ray& r, double ta, double tb, double ds, int i, int n) {
    const double a = ta + i * ds, b = i + 1 == n ? tb : ta + (i + 1) * ds;
    const double lo = a < r.cut0 ? r.cut0 : a, hi = b > r.cut1 ? r.cut1 : b;
    return lo == a && hi == b ? ds : hi - lo;
}

// Does [ta, tb] pass a limit of the ray's range (some slab is cut or dropped)?
inline bool crosses_range(const Ray& r, double ta, double tb) { return ta < r.cut0 || tb > r.cut1; }

// One pre-integrated piece [a, b] whose table position runs from fa to fb, clipped to
// the ray's range (the position is linear in t along the piece, so the clipped ends'
// positions follow from it).
inline void range_piece(const Ray& r, double a, double b, double fa, double fb, const Shading& sh,
                        Accum& acc) {
    if (a < r.cut0 || b > r.cut1) {
        const double lo = std::max(a, r.cut0), hi = std::min(b, r.cut1);
        if (!(hi > lo)) return;
        const double slope = (fb - fa) / (b - a);
        sh.pre->piece(fa + (lo - a) * slope, fa + (hi - a) * slope, (hi - lo) * sh.inv_unit, acc);
        return;
    }
    sh.pre->piece(fa, fb, (b - a) * sh.inv_unit, acc);
}

// The samples_per_cell pre-integrated pieces of [ta, tb], each ds long (the last one
// ends at tb exactly); position(i, t) is the table position at piece end i (0..n), which
// lies at ray parameter t.
template <typename Position>
inline void integrate_pieces(const Ray& r, double ta, double tb, double ds, const Shading& sh,
                             Position position, Accum& acc) {
    const int n = sh.samples;
    double a = ta, fa = position(0, ta);
    for (int i = 0; i < n; ++i) {
        const double b = i + 1 == n ? tb : ta + (i + 1) * ds;
        const double fb = position(i + 1, b);
        range_piece(r, a, b, fa, fb, sh, acc);
        a = b;
        fa = fb;
    }
}

inline double clamp_unit(double x) { return x < 0 ? 0 : (x > 1 ? 1 : x); }

// Debug checks: cube parameter u of axis k at ray parameter t lies in [0, 1] up to the
// rounding of the coordinates it came from.
inline bool param_in_cube(const Ray& r, double t, const Vec3& lo, const Vec3& inv, int k,
                          double u) {
    const double scale = (std::fabs(r.o[k]) + std::fabs(t * r.d[k]) + std::fabs(lo[k])) * inv[k];
    const double tol = 1e-9 * (1.0 + scale);
    return u >= -tol && u <= 1.0 + tol;
}

// Cube parameters of sample i of a crossing cut into slabs ds long from ta, in the
// axis-aligned cube with lower corner lo and 1/size inv: its slab's midpoint. The
// crossing must lie in this cube (the caller's march chose it).
inline Vec3 box_sample(const Ray& r, double ta, double ds, int i, const Vec3& lo, const Vec3& inv) {
    const double t = ta + (i + 0.5) * ds;
    const Vec3 u{(r.o[0] + t * r.d[0] - lo[0]) * inv[0], (r.o[1] + t * r.d[1] - lo[1]) * inv[1],
                 (r.o[2] + t * r.d[2] - lo[2]) * inv[2]};
    AMRSTITCH_DCHECK(param_in_cube(r, t, lo, inv, 0, u[0]) &&
                     param_in_cube(r, t, lo, inv, 1, u[1]) &&
                     param_in_cube(r, t, lo, inv, 2, u[2]));
    return u;
}

// [ta, tb] inside an axis-aligned cube with lower corner lo and 1/size inv; its
// parameters are exactly linear in position, so sampled values are exact. The caller
// has already skipped transparent cells (Shading::skip), once per cell.
inline void integrate_box(const Ray& r, double ta, double tb, const Vec3& lo, const Vec3& inv,
                          const double* v, const Shading& sh, Accum& acc) {
    const int n = sh.samples;
    AMRSTITCH_DCHECK(n >= 1);
    const double ds = (tb - ta) / n;
    if (!(ds > 0)) return;
    if (sh.pre) {
        // Piece ends on the crossing; their parameters clamped, since the crossing's own
        // ends may lie outside the cube by rounding.
        auto position = [&](int, double t) {
            const double u0 = clamp_unit((r.o[0] + t * r.d[0] - lo[0]) * inv[0]);
            const double u1 = clamp_unit((r.o[1] + t * r.d[1] - lo[1]) * inv[1]);
            const double u2 = clamp_unit((r.o[2] + t * r.d[2] - lo[2]) * inv[2]);
            return sh.pre->position(*sh.tf, trilinear(v, u0, u1, u2));
        };
        integrate_pieces(r, ta, tb, ds, sh, position, acc);
        return;
    }
    const bool cut = crosses_range(r, ta, tb);
    double c[4];
    for (int i = 0; i < n; ++i) {
        double len = ds;
        if (cut && !((len = slab_in_range(r, ta, tb, ds, i, n)) > 0)) continue;
        const Vec3 u = box_sample(r, ta, ds, i, lo, inv);
        sh.shade(trilinear(v, u[0], u[1], u[2]), c);
        acc.sample(c, len * sh.inv_unit);
    }
}

// One hit of a general cell (positions and values of its 8 corners); like
// integrate_box, transparent cells are skipped by the caller and slabs are clipped to
// the ray's range.
void integrate_cell(const Ray& r, const CellHit& hit, const Vec3* position, const double* value,
                    const Shading& sh, Accum& acc);

// Cube parameters of world point x in the cell (Newton from guess, clamped to [0, 1]).
Vec3 invert_cell_map(const Vec3* position, const Vec3& x, Vec3 guess);

}  // namespace amrstitch
