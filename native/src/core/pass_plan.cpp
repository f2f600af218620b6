#include "core/pass_plan.h"

#include <algorithm>
#include <tuple>

#include "core/region_march.h"
#include "core/thread_pool.h"

namespace amrstitch {
namespace {

void off_screen(PassItem& it) {
    it.x0 = it.y0 = 0;
    it.x1 = it.y1 = -1;
}

// Items of the pass, in a fixed order: regions, blocks, explicit cells.
std::vector<PassItem> select_items(const Mesh& mesh, const DualBlocks& blocks,
                                   const PassLevels& pl) {
    std::vector<PassItem> items;
    const auto& regions = mesh.regular_regions();
    const auto& cells = mesh.explicit_cells();
    for (size_t i = 0; i < regions.size(); ++i) {
        const RegularRegion& r = regions[i];
        if (r.level < pl.coarsest || r.level > pl.finest || r.cubes.empty()) continue;
        PassItem it;
        it.index = static_cast<uint32_t>(i);
        it.kind = kRegion;
        it.level = static_cast<int16_t>(r.level);
        it.skip_holes = r.level < pl.finest && !r.holes.empty();
        it.split_holes =
            pl.top_down && r.level == pl.finest && pl.finest < pl.mesh_finest && !r.holes.empty();
        items.push_back(it);
    }
    for (size_t i = 0; i < blocks.blocks.size(); ++i) {
        const DualBlock& b = blocks.blocks[i];
        if (!cell_in_pass(pl, b.level, b.removed_at)) continue;
        PassItem it;
        it.index = static_cast<uint32_t>(i);
        it.kind = kBlock;
        it.level = static_cast<int16_t>(b.level);
        items.push_back(it);
    }
    for (size_t i = 0; i < cells.size(); ++i) {
        const ExplicitCell& c = cells[i];
        if (blocks.block_of_cell[i] != DualBlocks::kNone) continue;  // marched in its block
        if (!cell_in_pass(pl, c.level, c.removed_at)) continue;
        PassItem it;
        it.index = static_cast<uint32_t>(i);
        it.kind = kCell;
        it.level = c.level;
        items.push_back(it);
    }
    return items;
}

// select_items lists regions, then blocks, then explicit cells, each by index.
std::tuple<int, uint32_t> order_key(const PassItem& it) {
    const int rank = it.kind == kRegion ? 0 : (it.kind == kBlock ? 1 : 2);
    return {rank, it.index};
}

}  // namespace

std::vector<uint32_t> same_items(const std::vector<PassItem>& prev,
                                 const std::vector<PassItem>& next) {
    std::vector<uint32_t> out(next.size(), kNoItem);
    size_t i = 0, j = 0;
    while (i < prev.size() && j < next.size()) {
        const auto a = order_key(prev[i]), b = order_key(next[j]);
        if (a < b) {
            ++i;
        } else if (b < a) {
            ++j;
        } else {
            out[j++] = static_cast<uint32_t>(i++);
        }
    }
    return out;
}

bool cell_in_pass(const PassLevels& pl, int level, int32_t removed_at) {
    return pl.top_down
               ? (level <= pl.pass && pl.pass < removed_at)
               : (level >= pl.coarsest && level <= pl.finest && removed_at > pl.mesh_finest);
}

bool item_in_pass(const Mesh& mesh, const DualBlocks& blocks, const PassItem& it,
                  const PassLevels& pl) {
    if (it.kind == kRegion) return it.level >= pl.coarsest && it.level <= pl.finest;
    if (it.kind == kBlock) {
        const DualBlock& b = blocks.blocks[it.index];
        return cell_in_pass(pl, b.level, b.removed_at);
    }
    const ExplicitCell& c = mesh.explicit_cells()[it.index];
    return cell_in_pass(pl, c.level, c.removed_at);
}

PassLevels pass_levels_of(PassOrder order, int pass, int mesh_finest) {
    PassLevels pl;
    pl.top_down = order == PassOrder::TopDown;
    pl.pass = pass;
    pl.mesh_finest = mesh_finest;
    pl.coarsest = pl.top_down ? 0 : mesh_finest - pass;
    pl.finest = pl.top_down ? pass : mesh_finest;
    return pl;
}

PassPlan plan_pass(const Mesh& mesh, const DualBlocks& blocks, const Camera& camera,
                   const TransferFunction& tf, const RenderSettings& settings,
                   const PassLevels& levels, PassPlan* earlier) {
    PassPlan plan;
    plan.items = select_items(mesh, blocks, levels);
    if (earlier) plan.earlier = same_items(earlier->items, plan.items);
    const std::vector<uint32_t>& same = plan.earlier;
    std::vector<PassItem>& items = plan.items;
    const Hierarchy& h = mesh.hierarchy();
    const auto& regions = mesh.regular_regions();
    const auto& cells = mesh.explicit_cells();
    // Hole slots, so the parallel bounds step can write them in place.
    size_t nholes = 0;
    for (PassItem& it : items) {
        if (it.kind != kRegion || !(it.skip_holes || it.split_holes)) continue;
        it.hole_begin = static_cast<uint32_t>(nholes);
        nholes += regions[it.index].holes.size();
        it.hole_end = static_cast<uint32_t>(nholes);
    }
    plan.holes.resize(nholes);
    // Regions and blocks come first (select_items): only they have transparency bits, and
    // a slot per explicit cell would cost 24 bytes for each of millions.
    size_t nmarched = 0;
    while (nmarched < items.size() && items[nmarched].kind != kCell) ++nmarched;
    plan.clear.resize(nmarched);

    // Screen bounds, and the transparent cubes of each region (parallel over chunks).
    const size_t chunk = 4096;
    const size_t nchunks = (items.size() + chunk - 1) / chunk;
    parallel_for(nchunks, settings.threads, [&](size_t ci, int) {
        Vec3 pts[8];
        Mesh::CornerHints hints;
        const size_t end = std::min(items.size(), (ci + 1) * chunk);
        for (size_t k = ci * chunk; k < end; ++k) {
            PassItem& it = items[k];
            const Shading sh = shading_for(tf, settings, it.level);
            const uint32_t e = earlier ? same[k] : kNoItem;
            if (e != kNoItem) {
                // Same camera and transfer function: the same bounds and bits.
                const PassItem& was = earlier->items[e];
                it.x0 = was.x0;
                it.y0 = was.y0;
                it.x1 = was.x1;
                it.y1 = was.y1;
                it.culled = was.culled;
                if (it.kind == kCell) continue;
                plan.clear[k] = std::move(earlier->clear[e]);
                if (it.culled || !it.on_screen()) continue;
            } else if (it.kind == kCell) {
                const CellCorners cc = mesh.corners(cells[it.index], hints);
                if (!settings.check_watertight && sh.skip(cc.value.data())) {
                    it.culled = true;
                    continue;
                }
                for (int c = 0; c < 8; ++c) pts[c] = cc.position[c];
                if (!camera.pixel_bounds(pts, 8, it.x0, it.y0, it.x1, it.y1)) off_screen(it);
                continue;
            }
            const bool region = it.kind == kRegion;
            const RegularRegion* r = region ? &regions[it.index] : nullptr;
            const DualBlock* blk = region ? nullptr : &blocks.blocks[it.index];
            const IndexBox& cubes = region ? r->cubes : blk->cubes;
            if (e == kNoItem) {
                box_corners(h.cell_centre(it.level, cubes.lo),
                            h.cell_centre(it.level, plus1(cubes.hi)), pts);
                if (!camera.pixel_bounds(pts, 8, it.x0, it.y0, it.x1, it.y1)) {
                    off_screen(it);
                    continue;
                }
                // Transparency only for what is on screen: the bits cost a pass over cubes.
                transparent_cubes(region ? region_march(h, *r) : block_march(h, blocks, *blk), sh,
                                  plan.clear[k]);
                if (!settings.check_watertight && all_set(plan.clear[k], cubes.num_cells())) {
                    it.culled = true;
                    off_screen(it);
                    continue;
                }
            }
            for (uint32_t j = it.hole_begin; j < it.hole_end; ++j) {
                const IndexBox& hb = r->holes[j - it.hole_begin];
                HoleInfo& hi = plan.holes[j];
                hi.box = lattice_box(h, it.level, hb.lo, plus1(hb.hi));
                Vec3 hp[8];
                box_corners(hi.box.wlo, hi.box.whi, hp);
                if (!camera.pixel_bounds(hp, 8, hi.x0, hi.y0, hi.x1, hi.y1)) {
                    hi.x0 = hi.y0 = 0;
                    hi.x1 = hi.y1 = -1;
                }
            }
        }
    });
    return plan;
}

uint64_t item_cells(const Mesh& mesh, const DualBlocks& blocks, const PassItem& it) {
    if (it.kind == kBlock) return static_cast<uint64_t>(blocks.blocks[it.index].cubes.num_cells());
    if (it.kind != kRegion) return 1;
    const RegularRegion& r = mesh.regular_regions()[it.index];
    uint64_t n = static_cast<uint64_t>(r.cubes.num_cells());
    if (it.skip_holes) {
        for (const IndexBox& hb : r.holes) n -= static_cast<uint64_t>(hb.num_cells());
    }
    return n;
}

}  // namespace amrstitch
