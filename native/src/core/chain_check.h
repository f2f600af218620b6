// The chain check (DESIGN.md section 5): after all cells of a pass are projected, every
// pixel's segments must chain into one piece, from where the ray enters the pass's mesh
// to where it leaves it. A gap, or a chain end that is not the ray's own limit, is a
// crack when the point in the gap's middle, or just past the end, lies inside the pass's
// mesh (Mesh::holds), outer boundary included, so a ray's rendered length equals its
// length inside the mesh.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include "core/hierarchy.h"
#include "core/mesh.h"
#include "core/ray_cell.h"
#include "core/segment.h"

namespace amrstitch {

// The cells a pass shows, for point location: the levels >= min_level of `mesh`'s
// complete mesh (a bottom-up pass, or the complete one), or the whole of `mesh` built up
// to the pass's finest level (a top-down partial pass).
struct PassMesh {
    const Mesh* mesh = nullptr;
    int min_level = 0;
};

class ChainCheck {
  public:
    // Do the segments [b, e) of one pixel (sorted along the ray) chain into one piece
    // that spans the pass's mesh?
    bool chained(const Segment* b, const Segment* e, const Ray& ray, const PassMesh& pass);

  private:
    std::vector<std::pair<double, int>> nodes_;
    std::vector<double> tvals_;
    std::vector<size_t> parent_;
    std::vector<char> real_;
};

}  // namespace amrstitch
