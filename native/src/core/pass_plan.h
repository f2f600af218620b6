// Pass planning: which cells a progressive pass projects, where they land on screen, and
// which of them the transfer function makes transparent.
#pragma once

#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/dual_blocks.h"
#include "core/mesh.h"
#include "core/ray_cell.h"
#include "core/render_settings.h"

namespace amrstitch {

// kBlock: a dual block (dual_blocks.h), marched like a region without holes. Every
// DualHex explicit cell belongs to a block, so kCell items are the stitch cells.
enum ItemKind : uint8_t { kRegion = 0, kCell = 1, kBlock = 2 };

// A hole of a region (cubes a finer level fills) and its screen bounds.
struct HoleInfo {
    LatticeBox box;
    int x0, y0, x1, y1;
    // Can pixel (x, y)'s ray meet the hole?
    bool covers(int x, int y) const { return x >= x0 && x <= x1 && y >= y0 && y <= y1; }
};

// One thing a pass projects: a regular region, a dual block or an explicit cell.
struct PassItem {
    uint32_t index = 0;  // into the mesh's regions, the blocks or the mesh's explicit cells
    uint8_t kind = kRegion;
    bool skip_holes = false;  // a region whose holes finer cells fill in this pass
    // A region drawn whole whose holes the next (top-down) pass fills: its runs are cut
    // at the holes as there, the pieces inside them flagged Segment::kHolePiece, so that
    // the next pass keeps the others (pass_reuse.h).
    bool split_holes = false;
    bool culled = false;  // transparent, not projected (x1 < x0 too)
    int16_t level = 0;
    int x0 = 0, y0 = 0, x1 = -1, y1 = -1;   // inclusive pixel bounds; x1 < x0: off screen
    uint32_t hole_begin = 0, hole_end = 0;  // its holes in PassPlan::holes (skip or split)
    bool on_screen() const { return x0 <= x1; }
};

// The levels of one pass and the level whose dual box the pass must tile.
struct PassLevels {
    int coarsest = 0, finest = 0;
    bool top_down = true;
    int pass = 0;
    int mesh_finest = 0;  // finest level rendered: the mesh's, or below where levels are left out
};
PassLevels pass_levels_of(PassOrder order, int pass, int mesh_finest);
// Is a cell (or block) of `level`, replaced from pass removed_at on, part of the pass?
bool cell_in_pass(const PassLevels& pl, int level, int32_t removed_at);
// Is the item (of any pass) part of the pass pl?
bool item_in_pass(const Mesh& mesh, const DualBlocks& blocks, const PassItem& it,
                  const PassLevels& pl);

struct PassPlan {
    std::vector<PassItem> items;
    // Per item: its index in the `earlier` plan plan_pass was given (same_items), kNoItem
    // where that plan lacks it; empty without one.
    std::vector<uint32_t> earlier;
    std::vector<HoleInfo> holes;
    // Per region or block item (they come first in items): its transparent cubes and
    // groups of cubes (transparent_cubes in region_march.h).
    std::vector<std::vector<uint64_t>> clear;
};

// Selects the pass's items, then (in parallel) their screen bounds and transparency.
// `earlier` (optional) is the plan of another pass of the same render: the items the
// two share take their bounds and transparency from it (its bits are moved out).
PassPlan plan_pass(const Mesh& mesh, const DualBlocks& blocks, const Camera& camera,
                   const TransferFunction& tf, const RenderSettings& settings,
                   const PassLevels& levels, PassPlan* earlier = nullptr);

// For each item of `next`: the index of the same item (kind and index) in `prev`, or
// kNoItem. Both lists in select_items' order.
constexpr uint32_t kNoItem = 0xffffffffu;
std::vector<uint32_t> same_items(const std::vector<PassItem>& prev,
                                 const std::vector<PassItem>& next);

// Cells an item stands for in this pass (a region's holes belong to finer cells).
uint64_t item_cells(const Mesh& mesh, const DualBlocks& blocks, const PassItem& it);

}  // namespace amrstitch
