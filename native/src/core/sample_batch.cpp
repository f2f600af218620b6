#include "core/sample_batch.h"

#include <cmath>

namespace amrstitch {

void SampleBatch::flush(const Shading& sh, Accum& acc) {
    const int n = count_;
    if (n == 0) return;
    count_ = 0;
    constexpr int K = kCapacity;
    double c[4][K], o[K];
    bool live[K];

    // One lane's corner values, as trilinear() reads them.
    struct Lane {
        const double (&v)[8][K];
        int l;
        double operator[](int q) const { return v[q][l]; }
    };
    for (int l = 0; l < n; ++l) {
        double rgba[4];
        sh.shade(trilinear(Lane{v_, l}, u_[0][l], u_[1][l], u_[2][l]), rgba);
        for (int q = 0; q < 4; ++q) c[q][l] = rgba[q];
    }
    // Accum::sample's slab opacity, lane by lane; alpha 0 adds nothing.
    double lg[K], x[K];
    for (int l = 0; l < n; ++l) {
        const double a = c[3][l];
        const double ds = len_[l] * sh.inv_unit;
        live[l] = ds > 0 && a > 0;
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
