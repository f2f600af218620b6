#include "core/pass_reuse.h"

#include <algorithm>

namespace amrstitch {
namespace {

bool same_on_screen(const PassItem& a, const PassItem& b) {
    return a.culled == b.culled && a.x0 == b.x0 && a.y0 == b.y0 && a.x1 == b.x1 && a.y1 == b.y1 &&
           a.level == b.level;
}

// A region's runs: whole, or the pieces outside its holes, or (split) both the pieces
// outside and inside them.
enum class Runs : uint8_t { Whole, OutsideHoles, Split };

Runs runs_needed(const PassItem& it) {
    if (it.skip_holes) return Runs::OutsideHoles;
    return it.split_holes ? Runs::Split : Runs::Whole;
}

// What store_tile keeps of them: never the pieces inside holes.
Runs runs_stored(const PassItem& it) {
    return it.skip_holes || it.split_holes ? Runs::OutsideHoles : Runs::Whole;
}

}  // namespace

ReuseMap match_items(const std::vector<PassItem>& prev, const std::vector<PassItem>& next,
                     const std::vector<uint32_t>& same) {
    ReuseMap map;
    map.from_prev.assign(prev.size(), ReuseMap::kGone);
    map.status.assign(next.size(), ItemReuse::Fresh);
    for (size_t j = 0; j < next.size(); ++j) {
        const uint32_t i = same[j];
        if (i == kNoItem) continue;
        const PassItem &p = prev[i], &n = next[j];
        // Other bounds, or runs cut otherwise (a region that loses its holes, or that
        // gains them unsplit): emitted afresh, the old segments gone.
        if (!same_on_screen(p, n) || runs_stored(p) != runs_needed(n)) continue;
        map.status[j] = ItemReuse::Kept;
        map.from_prev[i] = static_cast<uint32_t>(j);
    }
    return map;
}

uint64_t push_kept(const StoredTile& stored, const ReuseMap& map, size_t npix, SegmentSink& sink) {
    uint64_t kept = 0;
    for (size_t p = 0; p < npix; ++p) {
        for (uint32_t s = stored.first[p]; s < stored.first[p + 1]; ++s) {
            Segment sg = stored.segs[s];
            const uint32_t k = map.from_prev[sg.source];
            if (k == ReuseMap::kGone) continue;
            sg.source = k;
            sink.push_segment(sg);
            ++kept;
        }
    }
    return kept;
}

void store_tile(SegmentSink& sink, size_t npix, const std::vector<uint8_t>& next_keeps,
                size_t budget, std::atomic<size_t>& used, StoredTile& stored) {
    stored.valid = false;
    // Compact into the stored buffers: only the segments the next pass can keep.
    stored.segs.clear();
    stored.first.assign(npix + 1, 0);
    for (size_t p = 0; p < npix; ++p) {
        for (const Segment* s = sink.begin(p); s < sink.end(p); ++s) {
            // Hole pieces: the next pass fills the holes with finer cells.
            if (next_keeps[s->source] && !(s->flags & Segment::kHolePiece)) {
                stored.segs.push_back(*s);
            }
        }
        stored.first[p + 1] = static_cast<uint32_t>(stored.segs.size());
    }
    const size_t bytes = stored.bytes();
    if (used.fetch_add(bytes) + bytes > budget) {
        used.fetch_sub(bytes);
        stored.release();
        return;
    }
    stored.valid = true;
}

}  // namespace amrstitch
