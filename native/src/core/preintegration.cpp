#include "core/preintegration.h"

#include <algorithm>
#include <utility>

namespace amrstitch {

namespace {
// Largest alpha taken (so tau stays finite): 1 - 2^-52.
constexpr double kMaxAlpha = 1.0 - 0x1p-52;
}  // namespace

std::array<double, 4> PreintegratedTable::integrand(const TransferFunction& tf,
                                                    const LevelStyle& style, double f) {
    double c[4];
    tf.lookup_position(f, c);
    TransferFunction::apply_level(style, c);  // changes nothing at weights of 1
    const double tau = -std::log1p(-std::min(c[3], kMaxAlpha));
    return {tau, tau * c[0], tau * c[1], tau * c[2]};
}

PreintegratedTable::PreintegratedTable(const TransferFunction& tf, const LevelStyle& style) {
    const int entries = static_cast<int>(tf.table().size());
    far_ = 1e12 * entries;
    // Nodes per table interval: doubled until g between nodes is linear to kTolerance
    // at every cell's midpoint (tau = -ln(1 - a) is convex in a, so a steep alpha near 1
    // needs more, and so do the kinks of the level transform's clamps), up to kMaxNodes.
    for (substeps_ = 1;; substeps_ *= 2) {
        last_ = (entries - 1) * substeps_;
        step_ = 1.0 / substeps_;
        g_.resize(static_cast<size_t>(last_) + 1);
        for (int j = 0; j <= last_; ++j)
            g_[static_cast<size_t>(j)] = integrand(tf, style, j * step_);
        if (2 * last_ > kMaxNodes) break;
        // Relative to the value, with a floor of kFloor of the channel's largest value
        // (where alpha rises from 0 like a power, a relative error does not shrink).
        std::array<double, 4> floor{0, 0, 0, 0};
        for (const auto& v : g_) {
            for (int k = 0; k < 4; ++k) floor[k] = std::max(floor[k], kFloor * std::fabs(v[k]));
        }
        double worst = 0;
        for (int j = 0; j < last_ && worst <= kTolerance; ++j) {
            const std::array<double, 4> exact = integrand(tf, style, (j + 0.5) * step_);
            const auto &a = g_[static_cast<size_t>(j)], &b = g_[static_cast<size_t>(j) + 1];
            for (int k = 0; k < 4; ++k) {
                const double err = std::fabs(0.5 * (a[k] + b[k]) - exact[k]);
                worst = std::max(worst, err / (std::fabs(exact[k]) + floor[k] + 1e-300));
            }
        }
        if (worst <= kTolerance) break;
    }
    cum_.resize(g_.size());
    cum_[0] = {0, 0, 0, 0};
    for (size_t j = 1; j < g_.size(); ++j) {
        for (int k = 0; k < 4; ++k) {
            cum_[j][k] = cum_[j - 1][k] + 0.5 * step_ * (g_[j - 1][k] + g_[j][k]);
        }
    }
}

int PreintegratedTable::cell(double f) const {
    const double x = f * substeps_;  // in nodes (exact: a power of two)
    if (!(x >= 0)) return -1;        // also NaN, which no shaded cell gives
    if (x >= last_) return last_;
    return std::min(last_ - 1, static_cast<int>(x));
}

std::array<double, 4> PreintegratedTable::at(double f) const {
    const int j = cell(f);
    if (j < 0) return g_.front();
    if (j >= last_) return g_.back();
    const double w = f * substeps_ - j;
    const auto &a = g_[static_cast<size_t>(j)], &b = g_[static_cast<size_t>(j) + 1];
    return {a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1]), a[2] + w * (b[2] - a[2]),
            a[3] + w * (b[3] - a[3])};
}

std::array<double, 4> PreintegratedTable::integral(double x0, double x1) const {
    // g is linear inside the cell, so its integral is the length times the midpoint value.
    std::array<double, 4> m = at(0.5 * (x0 + x1));
    for (double& v : m) v *= x1 - x0;
    return m;
}

void PreintegratedTable::mean(double fa, double fb, std::array<double, 4>& out) const {
    if (fa > fb) std::swap(fa, fb);
    const int ja = cell(fa), jb = cell(fb);
    if (ja == jb) {
        out = at(0.5 * (fa + fb));
        return;
    }
    // [fa, fb] = the rest of fa's cell, whole cells (from the cumulative integral, node
    // ja + 1 to node jb), the start of fb's cell.
    const double up = (ja + 1) * step_, down = jb * step_;
    const std::array<double, 4> head = integral(fa, up), tail = integral(down, fb);
    const auto &c0 = cum_[static_cast<size_t>(ja + 1)], &c1 = cum_[static_cast<size_t>(jb)];
    const double inv = 1.0 / (fb - fa);
    for (int k = 0; k < 4; ++k) out[k] = (head[k] + (c1[k] - c0[k]) + tail[k]) * inv;
}

}  // namespace amrstitch
