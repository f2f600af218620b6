#include "core/dual_blocks.h"

#include <algorithm>
#include <array>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <tuple>

namespace amrstitch {
namespace {

// One DualHex cell, 24 bytes (a mesh holds millions): its cube relative to the level's
// cube base as ExplicitCell stores it, which orders cubes of one level as the absolute
// indices do.
struct Entry {
    int32_t removed_at;
    std::array<int32_t, 3> cube;
    uint32_t cell;
    int16_t level;
    // Grouped by level and lifetime, then z, y, x: a block's first cube comes first.
    auto order() const { return std::make_tuple(level, removed_at, cube[2], cube[1], cube[0]); }
};

}  // namespace

const DualBlocks& Mesh::dual_blocks() const {
    blocks_once_.run([this] { blocks_ = std::make_shared<DualBlocks>(build_dual_blocks(*this)); });
    return *blocks_;
}

size_t DualBlocks::memory_bytes() const {
    return blocks.capacity() * sizeof(DualBlock) + values.capacity() * sizeof(double) +
           values32.capacity() * sizeof(float) + block_of_cell.capacity() * sizeof(uint32_t);
}

DualBlocks build_dual_blocks(const Mesh& mesh) {
    const auto& cells = mesh.explicit_cells();
    const Hierarchy& h = mesh.hierarchy();
    DualBlocks out;
    out.block_of_cell.assign(cells.size(), DualBlocks::kNone);
    std::vector<Entry> e;
    for (size_t i = 0; i < cells.size(); ++i) {
        const ExplicitCell& c = cells[i];
        if (c.shape != CellShape::DualHex || c.split()) continue;
        e.push_back({c.removed_at, c.cube, static_cast<uint32_t>(i), c.level});
    }
    std::sort(e.begin(), e.end(),
              [](const Entry& a, const Entry& b) { return a.order() < b.order(); });
    std::vector<char> used(e.size(), 0);
    // The absolute lattice cube of entry k (the group's level's base added back).
    auto cube_at = [&](size_t k) { return mesh.cube_of(cells[e[k].cell]); };
    // The entry of (absolute) cube q in the group [g0, g1), or -1.
    auto find = [&](size_t g0, size_t g1, const Index3& q) -> ptrdiff_t {
        const Index3 first = cube_at(g0);
        std::array<int32_t, 3> rel;
        for (int a = 0; a < 3; ++a) {
            // Cubes of a level fit 32 bits relative to its base (mesh.h); q is at most one
            // step beyond the group's cubes.
            rel[a] = static_cast<int32_t>(q[a] - first[a] + e[g0].cube[static_cast<size_t>(a)]);
        }
        const Entry key{e[g0].removed_at, rel, 0, e[g0].level};
        auto it = std::lower_bound(
            e.begin() + static_cast<ptrdiff_t>(g0), e.begin() + static_cast<ptrdiff_t>(g1), key,
            [](const Entry& a, const Entry& b) { return a.order() < b.order(); });
        if (it == e.begin() + static_cast<ptrdiff_t>(g1) || it->cube != rel) return -1;
        return it - e.begin();
    };
    auto free_cube = [&](size_t g0, size_t g1, const Index3& q) {
        const ptrdiff_t k = find(g0, g1, q);
        return k >= 0 && !used[static_cast<size_t>(k)];
    };
    auto free_box = [&](size_t g0, size_t g1, const IndexBox& b) {
        for (int64_t z = b.lo[2]; z <= b.hi[2]; ++z) {
            for (int64_t y = b.lo[1]; y <= b.hi[1]; ++y) {
                for (int64_t x = b.lo[0]; x <= b.hi[0]; ++x) {
                    if (!free_cube(g0, g1, {x, y, z})) return false;
                }
            }
        }
        return true;
    };
    size_t g0 = 0, num_values = 0;
    while (g0 < e.size()) {
        size_t g1 = g0;
        while (g1 < e.size() && e[g1].level == e[g0].level && e[g1].removed_at == e[g0].removed_at)
            ++g1;
        for (size_t s = g0; s < g1; ++s) {
            if (used[s]) continue;
            const Index3 start = cube_at(s);
            IndexBox b{start, start};
            while (free_cube(g0, g1, {b.hi[0] + 1, b.lo[1], b.lo[2]})) ++b.hi[0];
            for (;;) {
                IndexBox row = b;
                row.lo[1] = row.hi[1] = b.hi[1] + 1;
                if (!free_box(g0, g1, row)) break;
                ++b.hi[1];
            }
            for (;;) {
                IndexBox slab = b;
                slab.lo[2] = slab.hi[2] = b.hi[2] + 1;
                if (!free_box(g0, g1, slab)) break;
                ++b.hi[2];
            }
            DualBlock blk;
            blk.level = e[s].level;
            blk.removed_at = e[s].removed_at;
            blk.cubes = b;
            blk.value_offset = num_values;
            num_values +=
                static_cast<size_t>((b.extent(0) + 1) * (b.extent(1) + 1) * (b.extent(2) + 1));
            const uint32_t id = static_cast<uint32_t>(out.blocks.size());
            for (int64_t z = b.lo[2]; z <= b.hi[2]; ++z) {
                for (int64_t y = b.lo[1]; y <= b.hi[1]; ++y) {
                    for (int64_t x = b.lo[0]; x <= b.hi[0]; ++x) {
                        const size_t k = static_cast<size_t>(find(g0, g1, {x, y, z}));
                        used[k] = 1;
                        out.block_of_cell[e[k].cell] = id;
                    }
                }
            }
            out.blocks.push_back(blk);
        }
        g0 = g1;
    }
    // Corner values, allocated once, in the hierarchy's storage (float32 values stay
    // exact): every lattice point of a block is a real cell of its level.
    const bool f32 = out.float32 = h.storage() == ValueStorage::Float32;
    if (f32) {
        out.values32.reserve(num_values);
    } else {
        out.values.reserve(num_values);
    }
    for (const DualBlock& blk : out.blocks) {
        const IndexBox& b = blk.cubes;
        for (int64_t z = b.lo[2]; z <= b.hi[2] + 1; ++z) {
            for (int64_t y = b.lo[1]; y <= b.hi[1] + 1; ++y) {
                for (int64_t x = b.lo[0]; x <= b.hi[0] + 1; ++x) {
                    const CellRef r = h.find(blk.level, {x, y, z});
                    if (!r.valid()) throw std::logic_error("dual block corner is no cell");
                    const double v = h.value(r.value_index);
                    if (f32) {
                        out.values32.push_back(static_cast<float>(v));
                    } else {
                        out.values.push_back(v);
                    }
                }
            }
        }
    }
    return out;
}

}  // namespace amrstitch
