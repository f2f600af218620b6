// Ray segments and emission-absorption compositing (paper equations 3 and 4).
#pragma once

#include <cmath>
#include <cstdint>

#include "core/check.h"

namespace amrstitch {

// A piece [t0, t1] of one pixel's ray with its transparency T and emission E (rgb,
// already attenuated inside the segment).
struct Segment {
    double t0, t1;
    double T;
    double E[3];
    uint32_t pixel;   // index inside the tile
    uint32_t flags;   // kInverted | kHolePiece
    uint32_t source;  // index of the pass item that made it (diagnostics, reuse)
    // t1 <= t0 from rounding at a grazed edge (kept for chaining).
    static constexpr uint32_t kInverted = 1;
    // The piece of a region's run inside one of its holes, which the next pass's finer
    // cells replace (pass_reuse.h); it composites like any other segment.
    static constexpr uint32_t kHolePiece = 2;
    bool inverted() const { return (flags & kInverted) != 0; }
    double key() const { return t0 < t1 ? t0 : t1; }
};

// Where the short series below apply: -expm1(x) for x above this, log1p(-a) for a below.
constexpr double kOpacitySeriesAbove = -0.0625;
constexpr double kLogSeriesBelow = 1e-3;

// -expm1(x) = -x (1 + x/2! + ... + x^8/9!) for x > kOpacitySeriesAbove: truncation below
// 1e-15 relative, half the cost of expm1. Estrin's scheme keeps the dependency chain short.
// D: double, or a vector of doubles (bench/sample_loop.cpp), computed lane by lane alike.
template <typename D>
inline D opacity_series(D x) {
    const D x2 = x * x, x4 = x2 * x2;
    const D p01 = 1.0 + x * (1.0 / 2);
    const D p23 = 1.0 / 6 + x * (1.0 / 24);
    const D p45 = 1.0 / 120 + x * (1.0 / 720);
    const D p67 = 1.0 / 5040 + x * (1.0 / 40320);
    return -x * ((p01 + x2 * p23) + x4 * ((p45 + x2 * p67) + x4 * (1.0 / 362880)));
}

// log1p(-a) for 0 <= a < kLogSeriesBelow: relative error below 1e-13.
template <typename D>
inline D log1m_series(D a) {
    return -a * (1.0 + a * (0.5 + a * (1.0 / 3 + a * 0.25)));
}

// 1 - exp(x) for an optical depth -x >= 0 (so o in [0, 1]), by the short series where x
// is small (same values as -expm1(x) to 1e-15 relative), exp elsewhere.
inline double opacity_of(double x) {
    return x > kOpacitySeriesAbove ? opacity_series(x) : 1.0 - std::exp(x);
}

// Front-to-back accumulation; also the merge of adjacent segments:
// T = T1 * T2 (equation 3), E = E1 + T1 * E2 (equation 4), S1 nearer the eye.
struct Accum {
    double T = 1.0;
    double E[3] = {0.0, 0.0, 0.0};

    inline void merge(double T2, const double* E2) {
        AMRSTITCH_DCHECK(T2 >= 0.0 && T2 <= 1.0);
        for (int k = 0; k < 3; ++k) E[k] += T * E2[k];
        T *= T2;
    }
    // One Riemann-sum sample (equations 6 to 8) of straight colour c[0..2] and slab
    // opacity c[3] over length ds: o = 1 - (1 - a)^ds = -expm1(ds * log1p(-a)) (stable
    // for tiny a and ds; a = 1 gives o = 1). ds <= 0 contributes nothing (no 0 * inf).
    inline void sample(const double* c, double ds) {
        const double a = c[3];
        if (!(ds > 0) || !(a > 0)) return;
        AMRSTITCH_DCHECK(a <= 1.0);  // the transfer function and level weights clamp alpha
        double o = 1.0;
        if (a < 1.0) {
            // log1p(-a) and -expm1(x) by short series where they are small (relative
            // error below 1e-13), plain log / exp elsewhere: same values, half the cost.
            const double lg = a < kLogSeriesBelow ? log1m_series(a) : std::log(1.0 - a);
            o = opacity_of(ds * lg);
        }
        const double w = T * o;
        E[0] += w * c[0];
        E[1] += w * c[1];
        E[2] += w * c[2];
        T *= 1.0 - o;
        AMRSTITCH_DCHECK(o >= 0.0 && o <= 1.0 && T >= 0.0);
    }
};

}  // namespace amrstitch
