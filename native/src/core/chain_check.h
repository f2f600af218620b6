// The chain check (DESIGN.md section 5): after all cells of a pass are projected, every
// pixel's segments must chain into one piece. A gap counts as a crack only inside the
// dual box of the pass's coarsest level, the region its cells must tile.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include "core/hierarchy.h"
#include "core/ray_cell.h"
#include "core/segment.h"

namespace amrstitch {

// Is p inside some lattice cube of `level` whose 8 corners are cells of that level?
bool inside_dual(const Hierarchy& h, int level, const Vec3& p);

class ChainCheck {
  public:
    explicit ChainCheck(const Hierarchy& h) : h_(&h) {}
    // Do the segments [b, e) of one pixel (sorted along the ray) chain into one piece?
    bool chained(const Segment* b, const Segment* e, const Ray& ray, int level);

  private:
    const Hierarchy* h_;
    std::vector<std::pair<double, int>> nodes_;
    std::vector<double> tvals_;
    std::vector<size_t> parent_;
    std::vector<char> real_;
};

}  // namespace amrstitch
