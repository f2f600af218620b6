// Progressive reuse's item matching (pass_reuse.h): which of a pass's items keep the
// previous pass's segments, which are emitted, and which old items are gone.
#include <gtest/gtest.h>

#include <atomic>
#include <utility>
#include <vector>

#include "core/pass_reuse.h"

namespace amrstitch {
namespace {

PassItem item(uint8_t kind, uint32_t index, bool skip_holes = false, int x1 = 9,
              bool split_holes = false) {
    PassItem it;
    it.kind = kind;
    it.index = index;
    it.skip_holes = skip_holes;
    it.split_holes = split_holes;
    it.x0 = it.y0 = 0;
    it.x1 = x1;
    it.y1 = 9;
    return it;
}

TEST(PassReuse, MatchesItemsByKindAndIndex) {
    // select_items' order: regions, blocks, explicit cells, each by index.
    const std::vector<PassItem> prev = {item(kRegion, 0, false, 9, true), item(kRegion, 1),
                                        item(kBlock, 0), item(kCell, 3), item(kCell, 5)};
    const std::vector<PassItem> next = {item(kRegion, 0, true), item(kRegion, 1),
                                        item(kRegion, 2),       item(kBlock, 0, false, 12),
                                        item(kCell, 5),         item(kCell, 7)};
    const ReuseMap m = match_items(prev, next, same_items(prev, next));
    ASSERT_EQ(m.status.size(), next.size());
    EXPECT_EQ(m.status[0], ItemReuse::Kept);  // split at the holes it now skips
    EXPECT_EQ(m.status[1], ItemReuse::Kept);
    EXPECT_EQ(m.status[2], ItemReuse::Fresh);  // new
    EXPECT_EQ(m.status[3], ItemReuse::Fresh);  // other screen bounds: nothing kept
    EXPECT_EQ(m.status[4], ItemReuse::Kept);
    EXPECT_EQ(m.status[5], ItemReuse::Fresh);
    const std::vector<uint32_t> from = {0, 1, ReuseMap::kGone, ReuseMap::kGone, 4};
    EXPECT_EQ(m.from_prev, from);
}

TEST(PassReuse, RunsCutOtherwiseKeepNothing) {
    const PassItem whole = item(kRegion, 0), skip = item(kRegion, 0, true),
                   split = item(kRegion, 0, false, 9, true);
    // Loses its holes; gains them but was drawn whole; needs the hole pieces, which
    // are never stored.
    for (const auto& [p, n] : {std::pair{skip, whole}, std::pair{whole, skip},
                               std::pair{split, whole}, std::pair{whole, split}}) {
        const std::vector<PassItem> prev = {p}, next = {n};
        const ReuseMap m = match_items(prev, next, same_items(prev, next));
        EXPECT_EQ(m.status[0], ItemReuse::Fresh);
        EXPECT_EQ(m.from_prev[0], ReuseMap::kGone);
    }
    const std::vector<PassItem> both = {skip};
    EXPECT_EQ(match_items(both, both, same_items(both, both)).status[0], ItemReuse::Kept);
}

TEST(PassReuse, HolePiecesAreNotStored) {
    SegmentSink sink;
    sink.set_source(0);
    Accum a;
    a.T = 0.5;
    sink.push(0, 0.0, 1.0, a);
    sink.push(0, 1.0, 2.0, a, Segment::kHolePiece);
    sink.push(1, 0.5, 1.5, a);
    sink.sort_by_pixel(2);
    std::atomic<size_t> used{0};
    StoredTile stored;
    store_tile(sink, 2, {1}, size_t{1} << 20, used, stored);
    ASSERT_TRUE(stored.valid);
    ASSERT_EQ(stored.segs.size(), 2u);
    EXPECT_EQ(stored.segs[0].t1, 1.0);
    EXPECT_EQ(stored.segs[1].pixel, 1u);
    EXPECT_EQ(stored.first, (std::vector<uint32_t>{0, 1, 2}));
}

}  // namespace
}  // namespace amrstitch
