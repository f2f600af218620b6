// Compositing one pixel: its sorted segments merged front to back (paper equations 3
// and 4), then the premultiplied background behind them.
#pragma once

#include <array>

#include "core/segment.h"

namespace amrstitch {

inline Accum composite(const Segment* b, const Segment* e) {
    Accum acc;
    for (const Segment* s = b; s < e; ++s) acc.merge(s->T, s->E);
    return acc;
}

// Premultiplied RGBA of the accumulated volume over the background (float or double).
template <typename T>
inline void write_pixel(const Accum& acc, const std::array<double, 4>& bg, T* out) {
    out[0] = static_cast<T>(acc.E[0] + acc.T * bg[0]);
    out[1] = static_cast<T>(acc.E[1] + acc.T * bg[1]);
    out[2] = static_cast<T>(acc.E[2] + acc.T * bg[2]);
    out[3] = static_cast<T>(1.0 - acc.T + acc.T * bg[3]);
}

}  // namespace amrstitch
