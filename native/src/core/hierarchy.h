// An immutable, validated AMR hierarchy: levels of non-overlapping boxes with
// cell-centred data of one field (float64, x fastest per box).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/index_box.h"
#include "core/level_index.h"

namespace amrstitch {

struct Level {
    std::vector<IndexBox> boxes;
    std::vector<size_t> offsets;  // start of each box in Hierarchy::values()
    Vec3 dx{1, 1, 1};
    int64_t ratio_to_finer = 0;  // 0 on the finest level
    IndexBox domain;             // the physical domain in this level's index space
    LevelIndex index;
};

// Where a cell's value lives: box and offset inside values().
struct CellRef {
    int32_t box = -1;
    size_t value_index = 0;
    bool valid() const { return box >= 0; }
};

// What the file says about itself; carried along, never interpreted by the core.
struct HierarchyInfo {
    std::string source = "<arrays>";  // file or folder, for messages
    std::string field = "value";      // the field whose values are loaded
    std::vector<std::string> fields;  // every field the file holds
    double time = 0.0;
};

class Hierarchy {
  public:
    int num_levels() const { return static_cast<int>(levels_.size()); }
    const Level& level(int l) const { return levels_[static_cast<size_t>(l)]; }
    const Vec3& origin() const { return origin_; }
    const std::vector<double>& values() const { return values_; }
    const double* box_data(int l, int b) const;
    // The cell (l, p) if some box of level l holds it.
    CellRef find(int l, const Index3& p) const;
    // Centre of cell p of level l in world coordinates.
    Vec3 cell_centre(int l, const Index3& p) const {
        const Level& lev = level(l);
        return {origin_[0] + (static_cast<double>(p[0]) + 0.5) * lev.dx[0],
                origin_[1] + (static_cast<double>(p[1]) + 0.5) * lev.dx[1],
                origin_[2] + (static_cast<double>(p[2]) + 0.5) * lev.dx[2]};
    }
    // Min and max over all finite values (NaN marks "no data").
    double value_min() const { return vmin_; }
    double value_max() const { return vmax_; }
    size_t num_cells() const { return values_.size(); }
    size_t memory_bytes() const;

    const std::string& source() const { return info_.source; }
    const HierarchyInfo& info() const { return info_; }

  private:
    friend class HierarchyBuilder;
    std::vector<Level> levels_;
    std::vector<double> values_;
    Vec3 origin_{0, 0, 0};
    double vmin_ = 0.0, vmax_ = 0.0;
    HierarchyInfo info_;
};

// Collects boxes and checks everything before the hierarchy exists.
class HierarchyBuilder {
  public:
    // ratios[l] refines level l into l+1; dx0 is the level-0 cell size.
    // domain0 is the physical domain in level-0 indices; empty means "the bounding box
    // of the level-0 boxes". info.source names the file in error messages.
    HierarchyBuilder(const Vec3& origin, const Vec3& dx0, const std::vector<int64_t>& ratios,
                     const IndexBox& domain0, HierarchyInfo info);

    // Copies one box; strides are in elements, so any numpy layout works.
    void add_box(int level, const IndexBox& box, const double* data, const Index3& strides);
    // Reserve a box and return where to write its values (x fastest).
    double* add_box_uninitialised(int level, const IndexBox& box);

    std::shared_ptr<Hierarchy> finish();

  private:
    std::string where(int level, int box) const;
    void validate_level(int l) const;
    void validate_nesting(int l) const;
    void validate_values();

    std::unique_ptr<Hierarchy> h_;
    std::vector<int64_t> ratios_;
};

}  // namespace amrstitch
