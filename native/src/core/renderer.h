// Progressive cell projection (DESIGN.md sections 5 and 6, paper sections 5 to 7).
//
// A pass projects a set of cells: regular regions and dual blocks (structured, marched
// cube by cube with a 3D DDA, one segment per run between holes; region_march.h) and
// the other explicit cells (one segment per cell crossing). The steps, one file each:
// pass planning (pass_plan.h: which cells, their screen bounds, transparency), tile
// binning (tile_bins.h), segment emission per tile (segment_emit.h) into the tile's
// segment sink (segment_sink.h: bucketed per pixel, sorted along the ray), the chain
// check (chain_check.h) and compositing (composite.h, equations 3 and 4). Cells
// transparent under the transfer function are culled unless the chain check asks for
// every cell.
//
// Passes build on each other (pass_reuse.h): a pass keeps its tiles' sorted segments,
// and the next pass emits only the items it changes, as the paper keeps each pixel's
// segment queue. The kept segments are bounded by RenderSettings::reuse_bytes, and
// segment storage while emitting by one tile per thread (peak_segment_bytes).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <utility>
#include <vector>

#include "core/camera.h"
#include "core/dual_blocks.h"
#include "core/integrate.h"
#include "core/mesh.h"
#include "core/pass_reuse.h"
#include "core/preintegration.h"
#include "core/render_settings.h"
#include "core/segment_emit.h"
#include "core/tile_bins.h"
#include "core/transfer_function.h"

namespace amrstitch {

// Midpoint sums converge as 1/n^2: far beyond this the error is rounding, not quadrature.
constexpr int kMaxSamplesPerCell = 4096;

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
    uint64_t segments = 0;            // segments composited (kept ones included)
    uint64_t reused_segments = 0;     // of those, kept from the previous pass
    uint64_t cell_crossings = 0;      // ray-cell crossings (transparent cells included)
    uint64_t shaded_crossings = 0;    // of those, the ones sampled (not transparent)
    // On screen below means over at least one pixel centre (Camera::pixel_bounds).
    uint64_t cells_projected = 0;  // cells (regular cubes + explicit cells) on screen
    uint64_t regions = 0;          // regular regions on screen
    uint64_t dual_blocks = 0;      // dual blocks on screen (their cubes count as explicit)
    uint64_t explicit_cells = 0;   // explicit cells on screen
    uint64_t culled_cells = 0;     // transparent cells not projected (check off)
    // Cells no pixel's ray can meet: outside the view, or between pixel centres.
    uint64_t unseen_cells = 0;
    uint64_t peak_segment_bytes = 0;  // segment buffers of all threads at their largest
    uint64_t bin_bytes = 0;           // tile bins
    uint64_t reuse_bytes = 0;         // segments this pass keeps for the next
    uint64_t reused_tiles = 0;        // tiles built on the previous pass's segments
    double seconds = 0.0;
};

struct PassResult {
    std::vector<float> image;     // height * width * 4, premultiplied RGBA, row 0 at the top
    std::vector<double> image64;  // the same in double, instead, with double_image
    std::vector<int> levels;      // levels this pass shows
    PassStats stats;
    bool complete = true;  // false when cancelled
    std::vector<Segment> debug_segments;
    std::vector<std::pair<int, uint32_t>> debug_items;  // (kind, index) of each one's item
};

class Renderer {
  public:
    Renderer(const Mesh& mesh, const Camera& camera, const TransferFunction& tf,
             RenderSettings settings);

    int num_passes() const { return finest_ + 1; }
    int finest_level() const { return finest_; }  // the finest level rendered
    // With min_cell_pixels > 0, per mesh level up to max_level: its cells' size on screen
    // (view_levels.h); empty otherwise.
    const std::vector<double>& level_cell_pixels() const { return cell_pixels_; }
    int width() const { return camera_.width(); }
    int height() const { return camera_.height(); }
    std::vector<int> pass_levels(int pass) const;
    PassResult render_pass(int pass, RenderControl* control) const;

  private:
    // The shading of one level's cells (with its pre-integrated table, when asked for).
    Shading shading(int level) const;
    // Rays of the tile's pixels with their ray ranges.
    void tile_rays(size_t t, const TileGrid& grid, TileRays& out) const;

    const Mesh& mesh_;
    const DualBlocks& blocks_;
    // What the last pass kept for the next (pass_reuse.h); one pass at a time.
    mutable std::mutex store_mutex_;
    mutable PassStore store_;
    Camera camera_;
    TransferFunction tf_;
    RenderSettings settings_;
    int finest_ = 0;
    std::vector<double> cell_pixels_;
    std::vector<PreintegratedTable> preintegrated_;  // per level 0..finest_, when asked for
};

}  // namespace amrstitch
