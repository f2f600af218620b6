// Segment emission: the ray segments one pass item (a region, a dual block or an
// explicit cell) makes in the pixels of one tile, pushed into the tile's sink.
#pragma once

#include <utility>
#include <vector>

#include "core/dual_blocks.h"
#include "core/mesh.h"
#include "core/pass_plan.h"
#include "core/region_march.h"
#include "core/segment_sink.h"

namespace amrstitch {

// The pixels of one tile and their rays (x fastest, tile-local indices).
struct TileRays {
    int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
    std::vector<Ray> rays;
    int width() const { return x1 - x0 + 1; }
    uint32_t pixel(int x, int y) const {
        return static_cast<uint32_t>((y - y0) * width() + (x - x0));
    }
    // A pixel whose ray range is empty gets no segments.
    static bool empty(const Ray& r) { return !(r.cut0 < r.cut1); }
};

class SegmentEmitter {
  public:
    SegmentEmitter(const Mesh& mesh, const DualBlocks& blocks, const PassPlan& plan,
                   bool exact_faces)
        : mesh_(mesh), blocks_(blocks), plan_(plan), exact_faces_(exact_faces) {}

    // Emits item k of the plan over the pixels of `tile` inside the item's bounds.
    void emit(size_t k, const Shading& sh, const TileRays& tile, SegmentSink& sink);
    const Crossings& crossings() const { return crossings_; }
    void reset_crossings() { crossings_ = Crossings{}; }

  private:
    void emit_march(const PassItem& it, const std::vector<uint64_t>& clear, const Shading& sh,
                    const TileRays& tile, int x0, int y0, int x1, int y1, SegmentSink& sink);
    // Marches [a, b] of the ray (where it is inside the ray's range) as one segment.
    void march_piece(uint32_t pix, const Ray& ray, double a, double b, const RegionMarch& rc,
                     const Shading& sh, uint32_t flags, SegmentSink& sink);
    void emit_cell(const PassItem& it, const Shading& sh, const TileRays& tile, int x0, int y0,
                   int x1, int y1, SegmentSink& sink);

    const Mesh& mesh_;
    const DualBlocks& blocks_;
    const PassPlan& plan_;
    bool exact_faces_;
    Crossings crossings_;
    std::vector<std::pair<double, double>> cuts_;
    std::vector<const HoleInfo*> holes_;
    Mesh::CornerHints hints_;  // of the last explicit cell, for the next one
};

}  // namespace amrstitch
