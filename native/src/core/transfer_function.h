// The base transfer function (DESIGN.md section 6, paper section 7): an RGBA table sampled
// evenly over [vmin, vmax] (or over [log10 vmin, log10 vmax]), linearly interpolated and
// clamped outside. Alpha a is the opacity of a slab one world unit thick, so the
// extinction is tau = -ln(1 - a) per unit length (`unit`, default 1) (paper equation 5) and the
// emission C * tau. NaN data ("no data") is transparent.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace amrstitch {

// Largest colour a table entry may have: emission composited along a ray stays below the
// largest entry, so images stay finite in float32 (largest value 3.4e38).
constexpr double kMaxColour = 1e38;

// Per-level weights: opacity a -> min(1, opacity * a); the colour's HSV saturation is
// multiplied by `saturation` (clamped to 1). Weights of exactly 1 change nothing.
struct LevelStyle {
    double opacity = 1.0;
    double saturation = 1.0;
};

class TransferFunction {
  public:
    // unit: the world length that alpha refers to (1 world unit by default); scaling a
    // scene and its unit together leaves the image unchanged.
    TransferFunction(std::vector<std::array<double, 4>> rgba, double vmin, double vmax,
                     bool log_scale, double unit = 1.0);

    const std::vector<std::array<double, 4>>& table() const { return table_; }
    double vmin() const { return vmin_; }
    double vmax() const { return vmax_; }
    bool log_scale() const { return log_; }
    double unit() const { return unit_; }
    // The same function with alpha referring to another length (the renderer's frame
    // units); unlike the constructor, any unit >= 0 is taken as it is.
    TransferFunction with_unit(double unit) const {
        TransferFunction t = *this;
        t.unit_ = unit;
        return t;
    }

    // Interpolated straight (not premultiplied) colour and alpha at a data value.
    inline void lookup(double value, double out[4]) const {
        if (std::isnan(value)) {
            out[0] = out[1] = out[2] = out[3] = 0.0;
            return;
        }
        lookup_position(position(value), out);
    }

    // The same at table position f in [0, K-1] (K entries).
    inline void lookup_position(double f, double out[4]) const {
        const size_t i = static_cast<size_t>(f);
        const auto& a = table_[i];
        if (i + 1 >= table_.size()) {
            for (int k = 0; k < 4; ++k) out[k] = a[k];
            return;
        }
        const auto& b = table_[i + 1];
        const double w = f - static_cast<double>(i);
        for (int k = 0; k < 4; ++k) out[k] = a[k] + w * (b[k] - a[k]);
    }

    // True when alpha is 0 for every value in [lo, hi] (so every sample of a cell whose
    // corner values span at most [lo, hi] is transparent and can be skipped exactly).
    inline bool transparent(double lo, double hi) const {
        const double flo = position(lo), fhi = position(hi);
        const size_t i0 = static_cast<size_t>(flo);
        const size_t i1 = std::min(table_.size() - 1, static_cast<size_t>(std::ceil(fhi)));
        return opaque_before_[i1 + 1] == opaque_before_[i0];
    }

    // The level transform, in place on a straight colour and alpha.
    static inline void apply_level(const LevelStyle& s, double c[4]) {
        if (s.opacity != 1.0) c[3] = std::min(1.0, s.opacity * c[3]);
        if (s.saturation != 1.0) {
            // HSV with hue and value fixed: c' = v - (s'/s) (v - c), s = (v - min) / v.
            const double v = std::max(c[0], std::max(c[1], c[2]));
            const double m = std::min(c[0], std::min(c[1], c[2]));
            if (v > 0 && v > m) {
                const double sat = (v - m) / v;
                const double target = std::min(1.0, sat * s.saturation);
                const double k = target / sat;
                // Clamped: at full saturation the smallest channel is 0 up to rounding,
                // which must not leave a negative colour.
                for (int i = 0; i < 3; ++i) c[i] = std::max(0.0, v - k * (v - c[i]));
            }
        }
    }

    // Table position of a (non-NaN) value, not clamped to [0, K-1]: linear in the value
    // (in log10 of it on a log scale, where values <= 0 give -inf).
    inline double unclamped_position(double value) const {
        double x = value;
        if (log_) x = value > 0 ? std::log10(value) : -INFINITY;
        return (x * prescale_ - x0_) * scale_;
    }

  private:
    // Table position in [0, K-1] of a (non-NaN) value.
    inline double position(double value) const {
        double f = unclamped_position(value);
        if (!(f > 0)) f = 0;  // also catches -inf
        if (f > last_) f = last_;
        return f;
    }

    std::vector<std::array<double, 4>> table_;
    std::vector<size_t> opaque_before_;  // entries with alpha > 0 among the first i
    double vmin_, vmax_;
    bool log_;
    double unit_ = 1.0;
    // Values are multiplied by prescale_ (a power of two, 1 for ordinary ranges) so that a
    // span that under- or overflows double still maps onto the table.
    double prescale_ = 1, x0_ = 0, scale_ = 0, last_ = 0;
};

}  // namespace amrstitch
