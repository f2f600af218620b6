#include "core/segment_sink.h"

#include <algorithm>
#include <utility>

namespace amrstitch {

void SegmentSink::push(uint32_t pixel, double t0, double t1, const Accum& acc, uint32_t flags) {
    if (!keep_empty_ && acc.T == 1.0 && acc.E[0] == 0.0 && acc.E[1] == 0.0 && acc.E[2] == 0.0) {
        return;
    }
    Segment s;
    s.t0 = t0;
    s.t1 = t1;
    s.T = acc.T;
    s.E[0] = acc.E[0];
    s.E[1] = acc.E[1];
    s.E[2] = acc.E[2];
    s.pixel = pixel;
    s.flags = flags | (t1 <= t0 ? Segment::kInverted : 0);
    s.source = source_;
    segs_.push_back(s);
}

void SegmentSink::push_in_range(uint32_t pixel, const Ray& ray, double t0, double t1,
                                const Accum& acc, uint32_t flags) {
    if (t0 < ray.cut0 || t1 > ray.cut1) {
        if (t1 <= t0) {
            if (t1 < ray.cut0 || t0 > ray.cut1) return;  // a link outside the range
        } else {
            t0 = std::max(t0, ray.cut0);
            t1 = std::min(t1, ray.cut1);
            if (!(t0 < t1)) return;
        }
    }
    push(pixel, t0, t1, acc, flags);
}

void SegmentSink::sort_by_pixel(size_t npix) {
    first_.assign(npix + 1, 0);
    for (const Segment& s : segs_) ++first_[s.pixel + 1];
    for (size_t p = 0; p < npix; ++p) first_[p + 1] += first_[p];
    cursor_.assign(first_.begin(), first_.end() - 1);
    sorted_.resize(segs_.size());
    for (const Segment& s : segs_) sorted_[cursor_[s.pixel]++] = s;
    std::swap(segs_, sorted_);
    for (size_t p = 0; p < npix; ++p) {
        if (first_[p + 1] - first_[p] < 2) continue;
        std::sort(segs_.begin() + first_[p], segs_.begin() + first_[p + 1],
                  [](const Segment& a, const Segment& b) {
                      const double ka = a.key(), kb = b.key();
                      if (ka != kb) return ka < kb;
                      if (a.inverted() != b.inverted()) return a.inverted();
                      return a.t0 < b.t0;
                  });
    }
    peak_ = std::max(peak_, segs_.size());
}

}  // namespace amrstitch
