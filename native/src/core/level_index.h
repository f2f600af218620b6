// Spatial index over the boxes of one level: which box holds cell (i, j, k)?
// Boxes are binned on a coarse uniform grid so a lookup touches a handful of boxes,
// whatever the number of boxes or the size of the level's index space.
#pragma once

#include <cstdint>
#include <vector>

#include "core/index_box.h"

namespace amrstitch {

class LevelIndex {
  public:
    LevelIndex() = default;
    explicit LevelIndex(const std::vector<IndexBox>& boxes);

    // Box holding cell p, or -1.
    int32_t find(const Index3& p) const;
    // Boxes intersecting `region` (appended to out, each once).
    void query(const IndexBox& region, std::vector<int32_t>& out) const;

    size_t memory_bytes() const;

  private:
    std::vector<IndexBox> boxes_;
    IndexBox bounds_;
    int bin_shift_ = 0;  // bins are 2^bin_shift_ cells wide: a shift, not a division
    Index3 bins_{0, 0, 0};
    std::vector<uint32_t> bin_start_;  // CSR: bin -> range in bin_boxes_
    std::vector<int32_t> bin_boxes_;

    int64_t bin_of(const Index3& bin) const {
        return bin[0] + bins_[0] * (bin[1] + bins_[1] * bin[2]);
    }
};

}  // namespace amrstitch
