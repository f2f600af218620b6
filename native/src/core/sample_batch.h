// The samples of several cube crossings of one ray, shaded together: the region march
// queues each crossing's samples, and a flush interpolates, looks up and converts them
// to slab opacities lane by lane (independent work the compiler vectorises), then
// composites them in the march's order. Every sample's value is computed by the same
// operations as integrate_box and Accum::sample, so images are bit for bit those of
// shading one crossing at a time.
#pragma once

#include <cstdint>

#include "core/integrate.h"

namespace amrstitch {

class SampleBatch {
  public:
    static constexpr int kCapacity = 16;  // samples

    // Can a crossing of these shading settings be queued? (Level weights,
    // pre-integration and more samples per crossing than fit take integrate_box.)
    static bool takes(const Shading& sh) {
        return sh.pre == nullptr && sh.plain_style && sh.samples <= kCapacity;
    }

    // Queues the samples of [ta, tb] in the axis-aligned cube with lower corner lo and
    // corner values d (the march's data layout: strides 1, sx, sxy), as integrate_box
    // places them; [ta, tb] must lie inside the ray's range (no slab is cut). Flushes
    // first where they do not fit.
    template <typename T>
    void add_box(const Ray& r, double ta, double tb, const Vec3& lo, const Vec3& inv, const T* d,
                 int64_t sx, int64_t sxy, const Shading& sh, Accum& acc) {
        const int n = sh.samples;
        const double ds = (tb - ta) / n;
        if (!(ds > 0)) return;
        if (count_ + n > kCapacity) flush(sh, acc);
        const double c[8] = {
            static_cast<double>(d[0]),        static_cast<double>(d[1]),
            static_cast<double>(d[sx]),       static_cast<double>(d[sx + 1]),
            static_cast<double>(d[sxy]),      static_cast<double>(d[sxy + 1]),
            static_cast<double>(d[sxy + sx]), static_cast<double>(d[sxy + sx + 1])};
        for (int i = 0; i < n; ++i, ++count_) {
            const Vec3 u = box_sample(r, ta, ds, i, lo, inv);
            for (int k = 0; k < 3; ++k) u_[k][count_] = u[k];
            for (int q = 0; q < 8; ++q) v_[q][count_] = c[q];
            len_[count_] = ds;
        }
    }

    // Shades and composites the queued samples into acc, in queue order.
    void flush(const Shading& sh, Accum& acc);
    bool empty() const { return count_ == 0; }

  private:
    int count_ = 0;
    double u_[3][kCapacity];  // cube parameters
    double v_[8][kCapacity];  // the cube's corner values
    double len_[kCapacity];   // slab length (ray parameter)
};

}  // namespace amrstitch
