// Progressive cell projection (DESIGN.md sections 5 and 6, paper sections 5 to 7).
//
// A pass projects a set of cells: regular regions and dual blocks (structured, marched
// cube by cube with a 3D DDA, one segment per run between holes; region_march.h) and
// the other explicit cells (one segment per cell crossing). The image is cut into
// tiles; a pass bins its cells into tiles by screen bounding box, worker threads take
// tiles, and per tile the segments of every pixel are bucketed, sorted along the ray,
// optionally checked for chaining, and composited (equations 3, 4). Cells transparent
// under the transfer function are culled unless the chain check asks for every cell.
//
// Memory trade against the paper: the paper keeps every pixel's segment queue between
// passes and erases the segments a finer level affects. We instead re-project the cells
// each pass keeps, tile by tile, so segment storage is bounded by one tile per thread
// (reported as peak_segment_bytes) at the price of projecting coarse cells again in
// every pass.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/dual_blocks.h"
#include "core/integrate.h"
#include "core/mesh.h"
#include "core/transfer_function.h"

namespace amrstitch {

enum class PassOrder : uint8_t { TopDown = 0, BottomUp = 1 };

// Midpoint sums converge as 1/n^2: far beyond this the error is rounding, not quadrature.
constexpr int kMaxSamplesPerCell = 4096;

struct RenderSettings {
    std::vector<LevelStyle> levels;  // per level; missing levels use weights 1
    PassOrder order = PassOrder::TopDown;
    int samples_per_cell = 2;
    Mapping mapping = Mapping::Linear;
    int threads = 0;                               // 0: all hardware threads
    int tile_size = 32;                            // pixels per tile side
    std::array<double, 4> background{0, 0, 0, 0};  // premultiplied RGBA behind the volume
    int debug_x = -1, debug_y = -1;  // copy this pixel's sorted segments into the result
    // Project every cell, transparent ones too, and check per pixel that the segments
    // chain (unchained_pixels). Off: cells and regions that are transparent under the
    // transfer function are culled and segments that carry nothing are dropped; merging
    // them is the identity (T = 1, E = 0), so the image is bit for bit the same.
    bool check_watertight = false;
};

// Shared with a UI thread: cancel() stops a pass between tiles; progress is the
// fraction of the current pass's tiles done.
struct RenderControl {
    std::atomic<bool> cancel{false};
    std::atomic<double> progress{0.0};
};

struct PassStats {
    // Pixels whose sorted segments overlap, or leave a gap inside the dual box of the
    // pass's coarsest level (the region its cells must tile).
    uint64_t unchained_pixels = 0;
    bool watertight_checked = false;  // unchained_pixels is only counted when checked
    uint64_t segments = 0;            // segments created
    uint64_t cell_crossings = 0;      // ray-cell crossings (transparent cells included)
    uint64_t shaded_crossings = 0;    // of those, the ones sampled (not transparent)
    uint64_t cells_projected = 0;     // cells (regular cubes + explicit cells) on screen
    uint64_t regions = 0;             // regular regions on screen
    uint64_t dual_blocks = 0;         // dual blocks on screen (their cubes count as explicit)
    uint64_t explicit_cells = 0;      // explicit cells on screen
    uint64_t culled_cells = 0;        // transparent cells not projected (check off)
    uint64_t peak_segment_bytes = 0;  // segment buffers of all threads at their largest
    uint64_t bin_bytes = 0;           // tile bins
    double seconds = 0.0;
};

struct PassResult {
    std::vector<float> image;  // height * width * 4, premultiplied RGBA, row 0 at the top
    std::vector<int> levels;   // levels this pass shows
    PassStats stats;
    bool complete = true;  // false when cancelled
    std::vector<Segment> debug_segments;
};

class Renderer {
  public:
    Renderer(const Mesh& mesh, const Camera& camera, const TransferFunction& tf,
             RenderSettings settings);

    int num_passes() const { return finest_ + 1; }
    int finest_level() const { return finest_; }
    int width() const { return camera_.width(); }
    int height() const { return camera_.height(); }
    std::vector<int> pass_levels(int pass) const;
    PassResult render_pass(int pass, RenderControl* control) const;

  private:
    struct Item;
    struct TileScratch;
    void render_tile(const std::vector<Item>& items, const uint32_t* bin, size_t bin_size,
                     int tile_x, int tile_y, int pass, TileScratch& scratch, float* image,
                     PassStats& stats, std::vector<Segment>* debug) const;
    bool inside_dual(int level, const Vec3& p) const;
    Shading shading_for(int level) const;
    bool chained(TileScratch& sc, size_t b, size_t e, const Ray& ray, int level) const;

    const Mesh& mesh_;
    const DualBlocks& blocks_;
    Camera camera_;
    TransferFunction tf_;
    RenderSettings settings_;
    int finest_ = 0;
};

}  // namespace amrstitch
