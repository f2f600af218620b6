// The segment sink of one tile: emitters push ray segments, then the sink buckets them
// by pixel and orders each pixel's segments along its ray for the chain check and the
// compositing.
#pragma once

#include <cstdint>
#include <vector>

#include "core/ray_cell.h"
#include "core/segment.h"

namespace amrstitch {

class SegmentSink {
  public:
    // keep_empty: keep segments that carry nothing (T = 1, E = 0); the chain check needs
    // them, the image does not (merging them is the identity).
    explicit SegmentSink(bool keep_empty = false) : keep_empty_(keep_empty) {}

    void clear() { segs_.clear(); }
    void set_source(uint32_t item) { source_ = item; }
    // `flags`: extra Segment flags (kHolePiece); kInverted is set from t0 and t1.
    void push(uint32_t pixel, double t0, double t1, const Accum& acc, uint32_t flags = 0);
    // push() of a piece [t0, t1] of the ray, restricted to the ray's range
    // [cut0, cut1]; pieces outside it (and links outside it) are dropped.
    void push_in_range(uint32_t pixel, const Ray& ray, double t0, double t1, const Accum& acc,
                       uint32_t flags = 0);
    // A segment as it is (kept from an earlier pass: already filtered and in range).
    void push_segment(const Segment& s) { segs_.push_back(s); }

    // Buckets the segments by pixel (a counting sort: linear, unlike one big sort of
    // 64-byte records) and sorts each pixel's few segments along the ray. A degenerate
    // (zero or inverted) link sorts by its smaller end and before a proper segment
    // starting there, so chains stay ordered.
    void sort_by_pixel(size_t npix);

    // After sort_by_pixel: pixel p's segments, ordered along its ray.
    const Segment* begin(size_t p) const { return segs_.data() + first_[p]; }
    const Segment* end(size_t p) const { return segs_.data() + first_[p + 1]; }
    size_t size() const { return segs_.size(); }
    size_t peak() const { return peak_; }

  private:
    bool keep_empty_;
    uint32_t source_ = 0;
    std::vector<Segment> segs_, sorted_;
    std::vector<uint32_t> first_, cursor_;
    size_t peak_ = 0;
};

}  // namespace amrstitch
