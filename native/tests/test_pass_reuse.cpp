// Progressive reuse's item matching (pass_reuse.h): which of a pass's items keep the
// previous pass's segments, which are emitted, and which old items are gone.
#include <gtest/gtest.h>

#include <vector>

#include "core/pass_reuse.h"

namespace amrstitch {
namespace {

PassItem item(uint8_t kind, uint32_t index, bool skip_holes = false, int x1 = 9) {
    PassItem it;
    it.kind = kind;
    it.index = index;
    it.skip_holes = skip_holes;
    it.x0 = it.y0 = 0;
    it.x1 = x1;
    it.y1 = 9;
    return it;
}

TEST(PassReuse, MatchesItemsByKindAndIndex) {
    // select_items' order: regions, blocks, explicit cells, each by index.
    const std::vector<PassItem> prev = {item(kRegion, 0), item(kRegion, 1), item(kBlock, 0),
                                        item(kCell, 3), item(kCell, 5)};
    const std::vector<PassItem> next = {item(kRegion, 0, true), item(kRegion, 1),
                                        item(kRegion, 2),       item(kBlock, 0, false, 12),
                                        item(kCell, 5),         item(kCell, 7)};
    const ReuseMap m = match_items(prev, next);
    ASSERT_EQ(m.status.size(), next.size());
    EXPECT_EQ(m.status[0], ItemReuse::Holed);  // gained holes
    EXPECT_EQ(m.status[1], ItemReuse::Kept);
    EXPECT_EQ(m.status[2], ItemReuse::Fresh);  // new
    EXPECT_EQ(m.status[3], ItemReuse::Fresh);  // other screen bounds: nothing kept
    EXPECT_EQ(m.status[4], ItemReuse::Kept);
    EXPECT_EQ(m.status[5], ItemReuse::Fresh);
    const std::vector<uint32_t> from = {0, 1, ReuseMap::kGone, ReuseMap::kGone, 4};
    EXPECT_EQ(m.from_prev, from);
}

TEST(PassReuse, ARegionThatLosesItsHolesKeepsNothing) {
    const ReuseMap m = match_items({item(kRegion, 0, true)}, {item(kRegion, 0, false)});
    EXPECT_EQ(m.status[0], ItemReuse::Fresh);
    EXPECT_EQ(m.from_prev[0], ReuseMap::kGone);
}

}  // namespace
}  // namespace amrstitch
