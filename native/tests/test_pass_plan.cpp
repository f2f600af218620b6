// Pass planning (core/pass_plan.h): the items come in select_items' order (regions, then
// dual blocks, then explicit cells), only the marched items (regions and blocks) get
// transparency bits (one per cube and one per group of cubes), and a later pass's plan
// takes the bits of the items it shares with an earlier one.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/mesh.h"
#include "core/pass_plan.h"
#include "core/region_march.h"
#include "core/transfer_function.h"
#include "test_util.h"

namespace amrstitch {
namespace {

int rank(const PassItem& it) { return it.kind == kRegion ? 0 : (it.kind == kBlock ? 1 : 2); }

// Checks one plan; returns how many explicit-cell items it has.
size_t check_plan(const PassPlan& plan, const Mesh& mesh, const DualBlocks& blocks) {
    size_t cells = 0, marched = 0;
    for (size_t k = 0; k < plan.items.size(); ++k) {
        const PassItem& it = plan.items[k];
        if (k > 0) {
            EXPECT_LE(rank(plan.items[k - 1]), rank(it)) << k;
        }
        if (it.kind == kCell) {
            ++cells;
            continue;
        }
        ++marched;
        if (it.culled || !it.on_screen()) continue;
        const IndexBox& cubes = it.kind == kRegion ? mesh.regular_regions()[it.index].cubes
                                                   : blocks.blocks[it.index].cubes;
        EXPECT_EQ(plan.clear[k].size(), transparency_words(cubes)) << k;
    }
    // One slot per marched item and none for the cells (millions in a large mesh).
    EXPECT_EQ(plan.clear.size(), marched);
    return cells;
}

TEST(PassPlan, TransparencyBitsOnlyForMarchedItems) {
    const Mesh mesh(testing::two_levels(), -1);
    const DualBlocks& blocks = mesh.dual_blocks();
    const Camera cam = Camera::look_at({12, -9, 10}, {4, 4, 4}, {0, 0, 1}, 40, 64, 48);
    // Opaque above 1.5 only: some cubes are transparent, so the bits carry information.
    const TransferFunction tf({{0.2, 0.3, 0.9, 0.0}, {0.9, 0.5, 0.1, 0.0}, {1.0, 0.9, 0.2, 0.8}},
                              0.0, 2.2, false);
    RenderSettings s;
    s.threads = 2;
    const PassPlan first = plan_pass(mesh, blocks, cam, tf, s, pass_levels_of(s.order, 0, 1));
    EXPECT_EQ(check_plan(first, mesh, blocks), 0u);  // level 0 alone: no stitch cells
    PassPlan earlier = first;
    const PassPlan second =
        plan_pass(mesh, blocks, cam, tf, s, pass_levels_of(s.order, 1, 1), &earlier);
    EXPECT_GT(check_plan(second, mesh, blocks), 0u);  // the stitch cells of level 1
    // The level-0 region the two passes share keeps its bits.
    ASSERT_EQ(second.earlier.size(), second.items.size());
    size_t shared = 0;
    for (size_t k = 0; k < second.items.size(); ++k) {
        const uint32_t e = second.earlier[k];
        if (e == kNoItem || second.items[k].kind == kCell || !second.items[k].on_screen()) {
            continue;
        }
        EXPECT_EQ(second.clear[k], first.clear[e]) << k;
        ++shared;
    }
    EXPECT_GT(shared, 0u);
}

}  // namespace
}  // namespace amrstitch
