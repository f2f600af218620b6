// The samples of several cube crossings of one ray, shaded together: the region march
// queues each crossing's samples, and a flush shades them (trilinear value, transfer
// function), converts them to slab opacities lane by lane (independent work the compiler
// vectorises, where one crossing at a time waits on each sample's log), then composites
// them in the march's order. Every sample's value is computed by the same operations as
// integrate_box and Accum::sample, so images are bit for bit those of shading one
// crossing at a time.
#pragma once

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
    // corner values v, as integrate_box places them; [ta, tb] must lie inside the ray's
    // range (no slab is cut). Flushes first where they do not fit.
    void add_box(const Ray& r, double ta, double tb, const Vec3& lo, const Vec3& inv,
                 const double* v, const Shading& sh, Accum& acc) {
        const int n = sh.samples;
        const double ds = (tb - ta) / n;
        if (!(ds > 0)) return;
        if (count_ + n > kCapacity) flush(sh, acc);
        for (int i = 0; i < n; ++i, ++count_) {
            const Vec3 u = box_sample(r, ta, ds, i, lo, inv);
            for (int k = 0; k < 3; ++k) u_[k][count_] = u[k];
            for (int q = 0; q < 8; ++q) v_[q][count_] = v[q];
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
