// An immutable, validated AMR hierarchy: levels of non-overlapping boxes with
// cell-centred data of one field (x fastest per box), stored as float64 or, to halve the
// values' memory, float32 (ValueStorage). Every computation reads a value as a double:
// a float32 hierarchy renders exactly as a float64 one holding the float32-rounded values.
//
// Two coordinate systems (issue 12, DESIGN.md section 10 "a frame for precision"):
//  - world: what the user and the files give (origin, dx of each level);
//  - the mesh frame, used by Mesh and Renderer for every computation: its origin is the
//    domain's low corner and its unit the finest level's x cell size (frame_scale). A
//    level's cell size in the frame is the (integer) product of the ratios below it times
//    the axis' aspect, and origin() is minus the domain's low index times level 0's, so
//    cell_centre() is exact and neither the domain's position (in the world or in index
//    space) nor the cell size enters the rounding. origin() and Level::dx are frame values:
//    world = world_corner + frame_scale * frame, world_corner being the world position of
//    the domain's low corner.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/index_box.h"
#include "core/level_index.h"

namespace amrstitch {

struct Level {
    std::vector<IndexBox> boxes;
    std::vector<size_t> offsets;  // start of each box in the hierarchy's values
    Vec3 dx{1, 1, 1};             // cell size in the mesh frame
    Vec3 world_dx{1, 1, 1};       // cell size in world units
    int64_t ratio_to_finer = 0;   // 0 on the finest level
    IndexBox domain;              // the physical domain in this level's index space
    Index3 frame_lo{0, 0, 0};     // the index whose low corner is frame position 0
    LevelIndex index;
};

// How a hierarchy stores its values.
enum class ValueStorage : uint8_t { Float64 = 0, Float32 = 1 };

// One box's values in their storage (exactly one pointer is set), read as doubles.
struct BoxValues {
    const double* f64 = nullptr;
    const float* f32 = nullptr;
    double operator[](int64_t i) const { return f32 ? static_cast<double>(f32[i]) : f64[i]; }
};

// Where a cell's value lives: box and offset inside the hierarchy's values.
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
    // Frame position of index 0's low corner (the domain's low corner is at frame 0).
    const Vec3& origin() const { return origin_; }
    const Vec3& world_origin() const { return world_origin_; }
    // World position of the domain's low corner (frame position 0).
    const Vec3& world_corner() const { return world_corner_; }
    // World length of one frame unit.
    double frame_scale() const { return frame_scale_; }
    // Relative to the domain's corner: world points near the data convert precisely
    // wherever the data sits.
    Vec3 to_frame(const Vec3& w) const {
        Vec3 f;
        for (int a = 0; a < 3; ++a) f[a] = (w[a] - world_corner_[a]) / frame_scale_;
        return f;
    }
    Vec3 to_world(const Vec3& f) const {
        Vec3 w;
        for (int a = 0; a < 3; ++a) w[a] = world_corner_[a] + f[a] * frame_scale_;
        return w;
    }
    ValueStorage storage() const { return storage_; }
    // Value number i (CellRef::value_index), as a double whatever the storage.
    double value(size_t i) const {
        return storage_ == ValueStorage::Float32 ? static_cast<double>(values32_[i]) : values_[i];
    }
    BoxValues box_values(int l, int b) const;
    // The cell (l, p) if some box of level l holds it.
    CellRef find(int l, const Index3& p) const;
    // The same, trying box `hint` first (-1: none): neighbouring cells share boxes.
    CellRef find(int l, const Index3& p, int32_t hint) const;
    // Centre of cell p of level l in the mesh frame (the one expression for lattice planes).
    Vec3 cell_centre(int l, const Index3& p) const {
        const Level& lev = level(l);
        return {origin_[0] + (static_cast<double>(p[0]) + 0.5) * lev.dx[0],
                origin_[1] + (static_cast<double>(p[1]) + 0.5) * lev.dx[1],
                origin_[2] + (static_cast<double>(p[2]) + 0.5) * lev.dx[2]};
    }
    // Min and max over all finite values (NaN marks "no data").
    double value_min() const { return vmin_; }
    double value_max() const { return vmax_; }
    size_t num_cells() const {
        return storage_ == ValueStorage::Float32 ? values32_.size() : values_.size();
    }
    size_t memory_bytes() const;

    const std::string& source() const { return info_.source; }
    const HierarchyInfo& info() const { return info_; }

  private:
    friend class HierarchyBuilder;
    std::vector<Level> levels_;
    ValueStorage storage_ = ValueStorage::Float64;
    std::vector<double> values_;   // with Float64 storage
    std::vector<float> values32_;  // with Float32 storage
    Vec3 origin_{0, 0, 0};
    Vec3 world_origin_{0, 0, 0};
    Vec3 world_corner_{0, 0, 0};
    double frame_scale_ = 1.0;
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
                     const IndexBox& domain0, HierarchyInfo info,
                     ValueStorage storage = ValueStorage::Float64);

    // Copies one box into the storage; strides are in elements, so any numpy layout
    // works. A finite double beyond float32's range, given to Float32 storage, is an error
    // naming the box (rounding it would turn it into an infinity).
    void add_box(int level, const IndexBox& box, const double* data, const Index3& strides);
    void add_box(int level, const IndexBox& box, const float* data, const Index3& strides);
    // Allocates room for `cells` values at once (a hint: more may follow), so the storage
    // neither grows by copying nor keeps unused capacity.
    void reserve(size_t cells);

    // Put frame position 0 at the low corner of level-0 cell `lo0` instead of the
    // domain's: a part of a larger hierarchy (a brick) then computes in the same frame as
    // the whole, bit for bit.
    void set_frame_corner(const Index3& lo0) {
        frame_corner_ = lo0;
        has_frame_corner_ = true;
    }

    std::shared_ptr<Hierarchy> finish();

  private:
    // Reserves a box's values (after checking the box) and returns its offset.
    size_t reserve_box(int level, const IndexBox& box);
    template <typename T>
    void copy_box(int level, const IndexBox& box, const T* data, const Index3& strides);
    template <typename T>
    void validate_values(const std::vector<T>& values);
    std::string where(int level, int box) const;
    void validate_level(int l) const;
    void validate_nesting(int l) const;
    void make_frame();
    void check_lattice_range() const;

    std::unique_ptr<Hierarchy> h_;
    Index3 frame_corner_{0, 0, 0};
    bool has_frame_corner_ = false;
    std::vector<int64_t> ratios_;
    Vec3 dx0_{1, 1, 1};
};

// Limits on lattice indices, so no index arithmetic can overflow and every lattice
// coordinate is an exact double. Corners given to the builder must satisfy |i| <= kMaxIndex;
// a level's indices times the ratios down to the finest level must stay below
// kMaxLattice (2^52, exact in double).
constexpr int64_t kMaxIndex = int64_t(1) << 60;
constexpr double kMaxLattice = 4503599627370496.0;  // 2^52

}  // namespace amrstitch
