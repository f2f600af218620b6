// Dual blocks: the mesh's explicit DualHex cells (cubes whose 8 corners are real cells of
// one level but lie in different boxes, e.g. the layer between two touching boxes)
// grouped into axis-aligned boxes of cubes, each with its corner values gathered into
// one array. The renderer marches a block like a regular region (one segment per ray
// crossing instead of one per cube), which is what makes box borders cheap.
//
// A block holds cubes of one level with one removed_at, so it enters and leaves the
// progressive passes exactly as its cells do. Its faces are lattice planes, the same
// ones its cells' faces are, so the renderer's watertightness rules are unchanged.
#pragma once

#include <cstdint>
#include <vector>

#include "core/index_box.h"
#include "core/mesh.h"

namespace amrstitch {

struct DualBlock {
    int level = 0;
    int32_t removed_at = kForever;
    IndexBox cubes;           // lower-corner lattice indices of its cubes
    size_t value_offset = 0;  // its (nx + 1) (ny + 1) (nz + 1) corner values, x fastest
};

struct DualBlocks {
    std::vector<DualBlock> blocks;
    // Corner values in the hierarchy's storage (they are its values, gathered): values32
    // with Float32 storage, values otherwise.
    bool float32 = false;
    std::vector<double> values;
    std::vector<float> values32;
    std::vector<uint32_t> block_of_cell;  // per explicit cell: its block, or kNone
    static constexpr uint32_t kNone = 0xffffffffu;

    BoxValues data(const DualBlock& b) const {
        BoxValues v;
        if (float32) {
            v.f32 = values32.data() + b.value_offset;
        } else {
            v.f64 = values.data() + b.value_offset;
        }
        return v;
    }
    size_t memory_bytes() const;
};

// Greedy: each block grows from its first cube along x, then y, then z while the whole
// next row or slab is made of unused cells of the same group.
DualBlocks build_dual_blocks(const Mesh& mesh);

}  // namespace amrstitch
