#include "core/sample_batch.h"

#include <cmath>

namespace amrstitch {

void SampleBatch::flush(const Shading& sh, Accum& acc) {
    const int n = count_;
    if (n == 0) return;
    count_ = 0;
    const TransferFunction& tf = *sh.tf;
    const auto& table = tf.table();
    const size_t entries = table.size();
    constexpr int K = kCapacity;
    double value[K], f[K], c[4][K], o[K];
    bool live[K];

    // trilinear(), lane by lane.
    for (int l = 0; l < n; ++l) {
        const double u = u_[0][l], w1 = u_[1][l], w2 = u_[2][l];
        const double a = v_[0][l] + u * (v_[1][l] - v_[0][l]);
        const double b = v_[2][l] + u * (v_[3][l] - v_[2][l]);
        const double cc = v_[4][l] + u * (v_[5][l] - v_[4][l]);
        const double d = v_[6][l] + u * (v_[7][l] - v_[6][l]);
        const double e = a + w1 * (b - a);
        const double g = cc + w1 * (d - cc);
        value[l] = e + w2 * (g - e);
    }
    // TransferFunction::position(): the table position, clamped to [0, K - 1].
    if (tf.log_scale()) {
        for (int l = 0; l < n; ++l) f[l] = tf.unclamped_position(value[l]);
    } else {
        const TransferFunction::LinearScale s = tf.linear_scale();
        for (int l = 0; l < n; ++l) f[l] = (value[l] * s.prescale - s.x0) * s.scale;
    }
    const double last = static_cast<double>(entries - 1);
    for (int l = 0; l < n; ++l) {
        double x = f[l];
        x = x > 0 ? x : 0;
        f[l] = x > last ? last : x;
    }
    // lookup_position(): the entries (a gather), then their interpolation.
    double lo[4][K], hi[4][K];
    for (int l = 0; l < n; ++l) {
        const size_t i = static_cast<size_t>(f[l]);
        const auto& a = table[i];
        // The last entry interpolates with itself, so it is taken as it is.
        const auto& b = i + 1 < entries ? table[i + 1] : a;
        for (int q = 0; q < 4; ++q) {
            lo[q][l] = a[q];
            hi[q][l] = b[q];
        }
        f[l] -= static_cast<double>(i);
    }
    for (int q = 0; q < 4; ++q) {
        for (int l = 0; l < n; ++l) c[q][l] = lo[q][l] + f[l] * (hi[q][l] - lo[q][l]);
    }
    // Accum::sample's slab opacity: NaN values ("no data") and alpha 0 add nothing.
    double lg[K], x[K];
    for (int l = 0; l < n; ++l) {
        const double a = std::isnan(value[l]) ? 0.0 : c[3][l];
        const double ds = len_[l] * sh.inv_unit;
        live[l] = ds > 0 && a > 0;
        c[3][l] = a;
        lg[l] = log1m_series(a);
        x[l] = ds;
    }
    for (int l = 0; l < n; ++l) {
        const double a = c[3][l];
        if (live[l] && a < 1.0 && !(a < kLogSeriesBelow)) lg[l] = std::log(1.0 - a);
    }
    for (int l = 0; l < n; ++l) x[l] *= lg[l];
    // opacity_of(): its series in every lane, exp in the lanes where it does not apply.
    for (int l = 0; l < n; ++l) o[l] = opacity_series(x[l]);
    for (int l = 0; l < n; ++l) {
        if (!live[l]) continue;
        if (!(c[3][l] < 1.0)) {
            o[l] = 1.0;
        } else if (!(x[l] > kOpacitySeriesAbove)) {
            o[l] = 1.0 - std::exp(x[l]);
        }
    }
    // Front to back, in the order the march queued them.
    for (int l = 0; l < n; ++l) {
        if (!live[l]) continue;
        AMRSTITCH_DCHECK(c[3][l] <= 1.0);
        const double w = acc.T * o[l];
        acc.E[0] += w * c[0][l];
        acc.E[1] += w * c[1][l];
        acc.E[2] += w * c[2][l];
        acc.T *= 1.0 - o[l];
        AMRSTITCH_DCHECK(o[l] >= 0.0 && o[l] <= 1.0 && acc.T >= 0.0);
    }
}

}  // namespace amrstitch
