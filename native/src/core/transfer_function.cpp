#include "core/transfer_function.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace amrstitch {

TransferFunction::TransferFunction(std::vector<std::array<double, 4>> rgba, double vmin,
                                   double vmax, bool log_scale, double unit)
    : table_(std::move(rgba)), vmin_(vmin), vmax_(vmax), log_(log_scale), unit_(unit) {
    if (!(unit > 0) || !std::isfinite(unit)) {
        throw std::invalid_argument("transfer function: unit must be positive and finite");
    }
    if (table_.empty()) throw std::invalid_argument("transfer function: empty rgba table");
    for (size_t i = 0; i < table_.size(); ++i) {
        const auto& e = table_[i];
        for (int k = 0; k < 4; ++k) {
            if (!std::isfinite(e[k]) || e[k] < 0) {
                throw std::invalid_argument("transfer function: entry " + std::to_string(i) +
                                            " must be finite and non-negative");
            }
        }
        if (std::max({e[0], e[1], e[2]}) > kMaxColour) {
            throw std::invalid_argument("transfer function: colour of entry " + std::to_string(i) +
                                        " is above 1e38 (the image is float32, whose largest "
                                        "value is 3.4e38)");
        }
        if (e[3] > 1) {
            throw std::invalid_argument("transfer function: alpha of entry " + std::to_string(i) +
                                        " is above 1");
        }
    }
    if (!std::isfinite(vmin) || !std::isfinite(vmax) || !(vmin < vmax)) {
        throw std::invalid_argument("transfer function: need finite vmin < vmax");
    }
    double x0 = vmin, x1 = vmax;
    if (log_) {
        if (!(vmin > 0)) throw std::invalid_argument("transfer function: log scale needs vmin > 0");
        x0 = std::log10(vmin);
        x1 = std::log10(vmax);
    }
    // Rescale by a power of two (exact) when x1 - x0 overflows or is so small that its
    // reciprocal overflows ([0, 1e-310], [-1.7e308, 1.7e308]).
    const double span = x1 - x0;
    if (!std::isfinite(span)) {
        prescale_ = 0.25;
    } else if (span < 1e-290) {
        prescale_ = std::ldexp(1.0, std::min(1000, -std::ilogb(span)));  // 2^1024 is inf
    }
    x0_ = x0 * prescale_;
    last_ = static_cast<double>(table_.size() - 1);
    scale_ = last_ / (x1 * prescale_ - x0_);
    if (!std::isfinite(scale_) || !(scale_ > 0)) {
        throw std::invalid_argument("transfer function: value range too narrow to resolve");
    }
    opaque_before_.assign(table_.size() + 1, 0);
    for (size_t i = 0; i < table_.size(); ++i) {
        opaque_before_[i + 1] = opaque_before_[i] + (table_[i][3] > 0 ? 1 : 0);
    }
}

}  // namespace amrstitch
