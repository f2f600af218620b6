// Pre-integrated transfer function (Engel, Kraus, Ertl 2001), a quality knob
// (RenderSettings::integration): a cell crossing is cut into samples_per_cell pieces, the
// value is taken as linear between the interpolant's values at each piece's ends, and
// each piece's optical depth and emission come from cumulative integrals of the transfer
// function over the value, one table lookup per piece end instead of a Riemann sum.
//
// Along a piece of length L whose table position runs linearly from fa to fb, with
// extinction tau(f) = -ln(1 - a(f)) per unit and emission k(f) = tau(f) c(f):
//   optical depth D = L * mean(tau),  opacity 1 - exp(-D),
//   emission      E = (1 - exp(-D)) * mean(k) / mean(tau),
// means taken over [fa, fb]. D is exact for that linear model; E ignores where in the
// piece the colour sits (the colour's extinction-weighted mean, attenuated as a whole),
// which is exact for a constant colour and converges as the pieces shrink (first order
// where an opacity band is narrower than a piece, whose depth then rests on the value's
// slope across the piece; bench/TRADEOFF.md measures both against the same references).
//
// tau and k are tabulated at nodes (the table's own alpha and colour, then the level
// transform) and taken as linear between them, so the means are exact integrals of that
// piecewise-linear model; the nodes per table interval are doubled until that model is
// within kTolerance of tau and k between nodes, relative to the value or kFloor of the
// channel's largest value, whichever is larger. Outside [0, K-1] the table
// clamps, so tau and k are constant there. An alpha of 1 (an opaque unit slab) is
// taken as 1 - 2^-52 (tau = 36 per unit), so very thin pieces of it are not opaque.
#pragma once

#include <array>
#include <cmath>
#include <vector>

#include "core/segment.h"
#include "core/transfer_function.h"

namespace amrstitch {

class PreintegratedTable {
  public:
    static constexpr double kTolerance = 1e-5;
    static constexpr double kFloor = 1e-2;
    static constexpr int kMaxNodes = 1 << 14;  // at most (1 MB of tables per level)

    PreintegratedTable() = default;
    PreintegratedTable(const TransferFunction& tf, const LevelStyle& style);

    // Table position of a (non-NaN) value as the pieces use it: unclamped (the table's
    // clamping is in the tabulated integrals), limited to +-far_ so that differences stay
    // finite (log-scale values <= 0 sit at the lower limit).
    inline double position(const TransferFunction& tf, double value) const {
        const double f = tf.unclamped_position(value);
        return f > -far_ ? (f < far_ ? f : far_) : -far_;  // also -inf
    }

    // Composites one piece of length len (in the opacity's units) whose table position
    // runs linearly from fa to fb (from position()) onto acc, front to back.
    inline void piece(double fa, double fb, double len, Accum& acc) const {
        if (!(len > 0)) return;
        std::array<double, 4> m;  // mean tau, mean k (rgb)
        mean(fa, fb, m);
        if (!(m[0] > 0)) return;
        const double D = len * m[0];
        const double o = opacity_of(-D);
        const double w = acc.T * o / m[0];
        acc.E[0] += w * m[1];
        acc.E[1] += w * m[2];
        acc.E[2] += w * m[3];
        acc.T *= 1.0 - o;
    }

    // Means of (tau, k) over table positions [fa, fb] (either order); the value at fa
    // when they are equal.
    void mean(double fa, double fb, std::array<double, 4>& out) const;

    // tau and k at table position f (the piecewise-linear model, constant beyond the ends).
    std::array<double, 4> at(double f) const;

  private:
    // Cell of position f: j between nodes j and j + 1, or -1 and last_ for the constant
    // extensions beyond the table's ends.
    int cell(double f) const;
    // Integral of g over [x0, x1], which lies inside one cell.
    std::array<double, 4> integral(double x0, double x1) const;

    static std::array<double, 4> integrand(const TransferFunction& tf, const LevelStyle& style,
                                           double f);

    double far_ = 0;    // |position| limit
    int substeps_ = 1;  // nodes per table interval (a power of two)
    double step_ = 1;   // 1 / substeps_
    int last_ = 0;      // index of the last node: (K - 1) * substeps_
    // Per node j (position j * step_): the integrand g = (tau, k) and its integral
    // from position 0 (trapezoids: exact for g linear between nodes).
    std::vector<std::array<double, 4>> g_, cum_;
};

}  // namespace amrstitch
