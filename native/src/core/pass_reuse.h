// Progressive reuse (issue 16): what one pass keeps for the next, so pass k + 1 does
// only the work its new level changes.
//
// Between two passes of one render most items are the same item (same kind and index,
// same screen bounds and transparency), and an item's segments in a pixel depend only
// on the item and the pixel's ray: so they are kept. Three kinds of item differ:
//   - items of the new pass that the old one lacks (the new level's cells and blocks,
//     the stitch cells towards it): emitted;
//   - items of the old pass that the new one lacks (cells the new level replaces):
//     their kept segments are dropped;
//   - regions that gain holes (top-down: level k's regions once level k + 1 fills part
//     of them). Pass k already cuts their runs at the holes (PassItem::split_holes) and
//     marks the pieces inside them; the pieces outside are what pass k + 1 marches, so
//     they are kept and the marked ones are not stored.
// A pixel's kept and new segments are then sorted and composited as in a pass from
// scratch; the segment set is the same, so the image is the same bit for bit. (Cutting
// a run at the holes changes pass k's own image only by the rounding of compositing
// the pieces: the samples are the same, the holes' faces being cube faces.)
#pragma once

#include <atomic>
#include <cstdint>
#include <vector>

#include "core/pass_plan.h"
#include "core/segment.h"
#include "core/segment_emit.h"
#include "core/segment_sink.h"

namespace amrstitch {

enum class ItemReuse : uint8_t {
    Kept = 0,   // segments come from the previous pass
    Fresh = 1,  // emitted in every pixel
};

// How this pass's items relate to the previous pass's (both in select_items' order).
struct ReuseMap {
    static constexpr uint32_t kGone = 0xffffffffu;
    std::vector<uint32_t> from_prev;  // per previous item: its index in this pass, or kGone
    std::vector<ItemReuse> status;    // per item of this pass
};
// `same`: same_items(prev, next) (PassPlan::earlier of the plan built on prev's).
ReuseMap match_items(const std::vector<PassItem>& prev, const std::vector<PassItem>& next,
                     const std::vector<uint32_t>& same);

// One tile's sorted segments (pixel p's are segs[first[p] .. first[p + 1])).
struct StoredTile {
    std::vector<Segment> segs;
    std::vector<uint32_t> first;
    bool valid = false;
    size_t bytes() const {
        return segs.capacity() * sizeof(Segment) + first.capacity() * sizeof(uint32_t);
    }
    void release() {
        valid = false;
        std::vector<Segment>().swap(segs);
        std::vector<uint32_t>().swap(first);
    }
};

// What a pass leaves for the next one.
struct PassStore {
    int pass = -1;  // the pass the tiles belong to; -1: nothing stored
    PassPlan plan;  // that pass's plan (the next one copies what its items share)
    std::vector<StoredTile> tiles;
    void clear() {
        pass = -1;
        plan = PassPlan{};
        for (StoredTile& t : tiles) t.release();
    }
};

// Pushes the stored segments of a tile of npix pixels that this pass keeps into sink
// (their source remapped to this pass's items). Returns how many.
uint64_t push_kept(const StoredTile& stored, const ReuseMap& map, size_t npix, SegmentSink& sink);

// Moves the sink's sorted segments into `stored`, keeping only those whose item is
// `next_keeps` (the next pass has it) and that are not hole pieces, while `used` (bytes
// of all tiles) stays within `budget`; otherwise the tile is released and the next pass
// emits it from scratch.
void store_tile(SegmentSink& sink, size_t npix, const std::vector<uint8_t>& next_keeps,
                size_t budget, std::atomic<size_t>& used, StoredTile& stored);

}  // namespace amrstitch
