// Corner resolution of explicit cells (Mesh::corners): each corner is the finest cell at
// or below the cube's level that holds the lattice point, found here by a direct search
// of the hierarchy (not the mesh's code). The mesh skips its own level for corners the
// build found elsewhere (ExplicitCell::own_corners) and tries the previous cell's boxes
// first (CornerHints); neither may change a corner, in any order of cells.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "core/mesh.h"
#include "test_util.h"

namespace amrstitch {
namespace {

constexpr Index3 kOffset[8] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0},
                               {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};

// Three levels at ratios 2 then 4: level 1 has two boxes that touch and one apart,
// level 2 refines parts of two of them, so stitch cells have corners one and two levels
// down, and cubes between touching boxes have corners in two boxes of one level.
std::shared_ptr<const Hierarchy> three_levels() {
    HierarchyInfo info;
    info.source = "<corners>";
    HierarchyBuilder b({0, 0, 0}, {1, 1, 1}, {2, 4}, IndexBox{{0, 0, 0}, {11, 11, 11}}, info);
    const auto fill = [&](int level, const IndexBox& box) {
        std::vector<double> v;
        for (int64_t k = box.lo[2]; k <= box.hi[2]; ++k)
            for (int64_t j = box.lo[1]; j <= box.hi[1]; ++j)
                for (int64_t i = box.lo[0]; i <= box.hi[0]; ++i) {
                    v.push_back(static_cast<double>(level * 1000000 + i * 10000 + j * 100 + k));
                }
        b.add_box(level, box, v.data(), {1, box.extent(0), box.extent(0) * box.extent(1)});
    };
    fill(0, IndexBox{{0, 0, 0}, {11, 11, 11}});
    fill(1, IndexBox{{2, 2, 2}, {9, 9, 9}});
    fill(1, IndexBox{{10, 2, 2}, {15, 7, 9}});
    fill(1, IndexBox{{14, 14, 14}, {19, 19, 19}});
    fill(2, IndexBox{{16, 16, 16}, {31, 31, 31}});
    fill(2, IndexBox{{40, 12, 12}, {55, 27, 27}});
    return b.finish();
}

// The finest cell of a level <= l holding lattice point p of level l: its level and
// index there (found by searching each level in turn).
bool finest_below(const Hierarchy& h, int l, const Index3& p, int& level, Index3& q, CellRef& ref) {
    Index3 x = p;
    for (int m = l; m >= 0; --m) {
        if (m < l) {
            const int64_t r = h.level(m).ratio_to_finer;
            for (int a = 0; a < 3; ++a) x[a] = floor_div(x[a], r);
        }
        ref = h.find(m, x);
        if (ref.valid()) {
            level = m;
            q = x;
            return true;
        }
    }
    return false;
}

// Checks every corner of one (unsplit) cell against the direct search.
void expect_corners(const Mesh& mesh, const ExplicitCell& cell, const CellCorners& cc) {
    const Hierarchy& h = mesh.hierarchy();
    const Index3 cube = mesh.cube_of(cell);
    for (int c = 0; c < 8; ++c) {
        const Index3 p{cube[0] + kOffset[c][0], cube[1] + kOffset[c][1], cube[2] + kOffset[c][2]};
        int level = -1;
        Index3 q;
        CellRef ref;
        ASSERT_TRUE(finest_below(h, cell.level, p, level, q, ref));
        EXPECT_EQ(cc.vertex[c], static_cast<uint32_t>(ref.value_index)) << c;
        EXPECT_EQ(cc.value[c], h.value(ref.value_index)) << c;
        EXPECT_EQ(cc.position[c], h.cell_centre(level, q)) << c;
        EXPECT_EQ((cell.own_corners >> c & 1) != 0, level == cell.level) << c;
    }
}

void check_mesh(const Mesh& mesh) {
    const auto& cells = mesh.explicit_cells();
    std::vector<size_t> order;
    size_t stitch = 0;
    for (size_t i = 0; i < cells.size(); ++i) {
        if (cells[i].split()) continue;
        order.push_back(i);
        if (cells[i].own_corners != 0xff) ++stitch;
    }
    ASSERT_GT(stitch, 0u);
    // In mesh order without hints, with one hints object (neighbours), and shuffled with
    // one hints object (every hint stale or from another level).
    Mesh::CornerHints hints;
    for (size_t i : order) {
        expect_corners(mesh, cells[i], mesh.corners(cells[i]));
        expect_corners(mesh, cells[i], mesh.corners(cells[i], hints));
    }
    std::mt19937_64 rng(7);
    std::shuffle(order.begin(), order.end(), rng);
    Mesh::CornerHints shuffled;
    for (size_t i : order) expect_corners(mesh, cells[i], mesh.corners(cells[i], shuffled));
}

TEST(MeshCorners, TwoLevelsMatchADirectSearch) { check_mesh(Mesh(testing::two_levels(), -1)); }

TEST(MeshCorners, ThreeLevelsAtRatiosTwoAndFourMatchADirectSearch) {
    check_mesh(Mesh(three_levels(), -1, 2));
}

}  // namespace
}  // namespace amrstitch
