// The chain check (DESIGN.md section 5): after all cells of a pass are projected, every
// pixel's segments must chain into one piece. A gap counts as a crack only where the
// pass's cells must tile: in a complete pass (all levels) that is the mesh itself, outer
// boundary included (Mesh::holds at the gap's middle and just past the chain's two
// ends, unless an end is the ray's own limit), so a ray's rendered length equals its
// length inside the mesh; in a partial pass, the dual box of its coarsest level.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include "core/hierarchy.h"
#include "core/mesh.h"
#include "core/ray_cell.h"
#include "core/segment.h"

namespace amrstitch {

// Is p inside some lattice cube of `level` whose 8 corners are cells of that level?
bool inside_dual(const Hierarchy& h, int level, const Vec3& p);

class ChainCheck {
  public:
    explicit ChainCheck(const Mesh& mesh) : mesh_(&mesh), h_(&mesh.hierarchy()) {}
    // Do the segments [b, e) of one pixel (sorted along the ray) chain into one piece?
    // `level`: the pass's coarsest level; `complete`: the pass renders the whole mesh.
    bool chained(const Segment* b, const Segment* e, const Ray& ray, int level, bool complete);

  private:
    bool gap_is_crack(const Ray& ray, double t0, double t1, int level, bool complete) const;
    bool end_is_crack(const Ray& ray, double t, double step) const;
    const Mesh* mesh_;
    const Hierarchy* h_;
    std::vector<std::pair<double, int>> nodes_;
    std::vector<double> tvals_;
    std::vector<size_t> parent_;
    std::vector<char> real_;
};

}  // namespace amrstitch
