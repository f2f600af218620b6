// The stitch mesh (DESIGN.md section 4): per level, the lattice of cell centres; each
// lattice cube whose corners are level-l cells or their coarser representatives is one
// cell, interpolated trilinearly in its cube parameters (u, v, w).
//
// Two kinds of cells, so that regular cells are never stored one by one:
//  - RegularRegion: the cubes whose 8 corners all lie in one box (implicit, structured).
//    Cubes with a corner covered by the next finer level form `holes`.
//  - ExplicitCell: every other emitted cube (box borders, cubes between touching boxes,
//    stitch cells with coarse corners), stored as its lattice cube only (24 bytes): the
//    corners are references to hierarchy cells, resolved on demand, never copies.
//
// Corner order: corner c sits at cube parameters (c & 1, (c >> 1) & 1, (c >> 2) & 1), i.e.
// bit 0 is x. Vertices are cells of the hierarchy: a vertex id is the cell's index in
// the hierarchy's values (CellRef::value_index; apexes of split cubes follow after the last cell),
// so two corners share a vertex id exactly when they share a representative cell.
//
// Lifetime (top-down progressive rendering, paper section 6): a cell of level l is part
// of pass k (levels 0..k rendered) when l <= k < removed_at. removed_at is l + 1 for a
// cube with a corner covered by level l + 1 (it is replaced when that level arrives),
// and kForever otherwise. The complete mesh is the cells with removed_at == kForever.
//
// What the renderer relies on (keep it true):
//  - vertex positions are exactly Hierarchy::cell_centre(level, index), the expression
//    used for every lattice plane, so shared planes give bit-identical ray parameters;
//  - holes of a region are disjoint, and the finer cells fill exactly their union;
//  - a DualHex cell is the lattice box cube_of(cell) .. cube_of(cell) + 1 of its level;
//  - two cells sharing a face list the same vertex ids on it.
#pragma once

#include <array>
#include <cstdint>
#include <exception>
#include <memory>
#include <vector>

#include "core/hierarchy.h"
#include "core/once.h"

namespace amrstitch {

constexpr int kForever = 1 << 20;
// ExplicitCell stores its level in 8 bits.
constexpr int kMaxMeshLevels = 128;
struct DualBlocks;

enum class CellShape : uint8_t {
    DualHex = 0,      // 8 distinct corners, all real cells of the cube's level (axis-aligned box)
    Hexahedron = 1,   // 8 distinct corners, some coarse (deformed hexahedron)
    Prism = 2,        // 6 distinct corners
    Pyramid = 3,      // 5 distinct corners
    Tetrahedron = 4,  // 4 distinct corners
    Other = 5,        // 7 distinct corners (concave corners of a union of boxes) or rarer
};

// Where the trilinear map of a collapsed cube folds (a convex corner of a fine box at
// ratio >= 3 pulls one corner so far in that the Jacobian turns negative there), the
// cube is split into one pyramid per non-degenerate face, all sharing the cube's
// centre as apex. Each piece is itself a collapsed cube (its top face is the apex), so
// faces, continuity with neighbours (the outer faces are unchanged) and linear
// reproduction are kept. Such pieces carry `split = true`.

struct RegularRegion {
    int level = 0;
    int box = 0;
    IndexBox cubes;               // lower-corner indices of the cubes: [box.lo, box.hi - 1]
    std::vector<IndexBox> holes;  // disjoint cube ranges with a corner covered by level + 1
};

struct ExplicitCell {
    // Lattice cube (lower corner) of its level, relative to the level's cube base
    // (Mesh::cube_of adds it back), so 32 bits suffice wherever the level's boxes sit.
    std::array<int32_t, 3> cube{0, 0, 0};
    int8_t level = 0;  // the mesh takes at most kMaxMeshLevels levels
    // Bit c set: corner c is a cell of the cube's own level (the build found it). The
    // others are looked up in coarser levels straight away, so that resolving a stitch
    // cell's corners in every pass does not search its level for cells it lacks.
    uint8_t own_corners = 0xff;
    CellShape shape = CellShape::DualHex;
    uint8_t face = 0;  // split pieces: the cube face (0..5) that is the piece's base
    int32_t removed_at = kForever;
    int32_t apex = -1;  // split pieces: index of the shared apex; corners 4..7 are the apex
    bool split() const { return apex >= 0; }
};
static_assert(sizeof(ExplicitCell) == 24, "millions of explicit cells: keep them small");

struct CellCounts {
    size_t dual_hexahedra = 0;  // regular dual cells, implicit and explicit
    size_t hexahedra = 0, prisms = 0, pyramids = 0, tetrahedra = 0, other = 0;
    size_t folded_cubes_split = 0;  // cubes replaced by face pyramids (their pieces are counted)
};

// Geometry of one cell, resolved for computation.
struct CellCorners {
    std::array<Vec3, 8> position;
    std::array<double, 8> value;
    std::array<uint32_t, 8> vertex;
};

class Mesh {
  public:
    // Builds cells of levels 0..max_level (max_level < 0: all levels) on `threads`
    // threads (0: all cores). The result is identical for every thread count.
    Mesh(std::shared_ptr<const Hierarchy> hierarchy, int max_level, int threads = 0);

    const Hierarchy& hierarchy() const { return *hierarchy_; }
    const std::shared_ptr<const Hierarchy>& shared_hierarchy() const { return hierarchy_; }
    int max_level() const { return max_level_; }

    const std::vector<RegularRegion>& regular_regions() const { return regions_; }
    const std::vector<ExplicitCell>& explicit_cells() const { return cells_; }

    Vec3 vertex_position(uint32_t v) const;
    double vertex_value(uint32_t v) const;
    CellCorners corners(const ExplicitCell& cell) const;
    // The same, trying the boxes that held the previous cell's corners first: cells
    // resolved one after another in mesh order are neighbours (the hints only speed up the
    // search; a stale hint is checked and ignored).
    struct CornerHints {
        int level = -1;
        int32_t own = -1, below = -1;  // boxes of `level` and of level - 1
    };
    CellCorners corners(const ExplicitCell& cell, CornerHints& hints) const;

    // Interpolated value at points of the mesh frame (Hierarchy::to_frame; NaN outside
    // every cell of the complete mesh). With `level`, also the level of the cell that
    // holds p (-1 outside): the level whose opacity and saturation weights the renderer
    // applies there. Thread-safe; the caller parallelises.
    double sample(const Vec3& p, int* level = nullptr) const;
    // Number of complete-mesh cells containing p (1 inside the tiling, 0 outside).
    int containing_cells(const Vec3& p) const;
    // Is p inside a complete-mesh cell of level >= min_level, decided as the renderer's
    // rules decide boundaries (regular cubes half-open, like rule 1's slabs) or, in
    // explicit cells, only strictly inside (1e-9 of the parameter cube)? A point just past
    // a chain's end that this holds is a crack. Used by the chain check; thread-safe.
    bool holds(const Vec3& p, int min_level = 0) const;

    CellCounts counts() const;  // complete mesh only
    double volume() const;      // complete mesh only, in frame units (world: * scale^3)
    // Smallest and largest Jacobian determinant over interior Gauss points of every
    // explicit complete-mesh cell, relative to the cell's level cell volume.
    // With `boundary`, the sample points include the cells' corners, edges and faces.
    std::array<double, 2> jacobian_range(bool boundary = false) const;
    size_t memory_bytes() const;
    // The DualHex cells grouped into blocks for rendering (dual_blocks.h), built on first
    // use and kept (not counted in memory_bytes). Thread-safe.
    const DualBlocks& dual_blocks() const;

    Index3 cube_of(const ExplicitCell& cell) const {
        const Index3& b = cube_base_[static_cast<size_t>(cell.level)];
        return {b[0] + cell.cube[0], b[1] + cell.cube[1], b[2] + cell.cube[2]};
    }

  private:
    struct Apex {
        Vec3 position;
        double value;
    };
    struct BoxStart {
        size_t offset;  // first value index of the box
        int32_t level, box;
    };
    // Representatives of the 8 corners of one lattice cube.
    struct CubeCorners {
        std::array<CellRef, 8> ref;
        std::array<int, 8> level;
        std::array<Index3, 8> index;  // of each representative, in its level
        bool all_real = true, any_covered = false, valid = false;
    };
    struct CellKey {
        std::array<int32_t, 3> cube;  // as ExplicitCell::cube
        uint32_t cell;
    };
    // A position in the serial order of shell rows of one level: box, then k, then j.
    struct ShellRow {
        size_t box = 0;
        int64_t k = 0, j = 0;
    };
    // One thread's share of a level's build (mesh_build.cpp): rows [begin, end).
    struct ShellTask {
        ShellRow begin, end;
    };
    // What one task emits, in serial order; apex indices are local to the task.
    struct ShellOut {
        std::vector<RegularRegion> regions;
        std::vector<ExplicitCell> cells;
        std::vector<Apex> apexes;
        size_t folded = 0;
        int radius = 1;
        std::exception_ptr error;
    };

    // need_covered: also any_covered (the mesh build's removed_at; not for rendering).
    // own: ExplicitCell::own_corners (0xff: search level l for every corner).
    // hints: as corners(cell, hints), updated (null: none).
    CubeCorners resolve(int l, const Index3& cube, bool need_covered, uint8_t own = 0xff,
                        CornerHints* hints = nullptr) const;
    CellCorners corners_from(const CubeCorners& resolved) const;
    void build_level(int l, int threads);
    RegularRegion regular_region(int l, size_t b) const;
    bool next_row(int l, ShellRow& row) const;
    int64_t row_cubes(int l, const ShellRow& row) const;
    void build_task(int l, const ShellTask& task, ShellOut& out) const;
    void append(ShellOut& out, int l);
    void emit_shell_cube(int l, int b, const Index3& cube, ShellOut& out) const;
    bool folds(const CellCorners& cc, int level) const;
    void emit_split(const ExplicitCell& cell, const CellCorners& cc, ShellOut& out) const;
    bool covered(int l, const Index3& p) const;
    // Finest cell of a level below l holding the centre of lattice point p of level l
    // (the caller found no cell of level l there).
    // hint: a box of level l - 1 to try first, updated to the one found there.
    bool representative(int l, const Index3& p, int& rep_level, CellRef& ref, Index3& rep_index,
                        int32_t& hint) const;
    bool relative_cube(int l, const Index3& c, std::array<int32_t, 3>& out) const;
    const std::vector<CellKey>& lookup(int l) const;
    bool regular_cube(int l, const Index3& c, int& box) const;
    // tol: parameter slack of the cell test (negative: strictly inside).
    int locate_explicit(int l, const Vec3& p, double* value, bool count_all,
                        double tol = 1e-10) const;
    // Lattice cube c of level l holding frame point p, and p's parameters t in it.
    void lattice_position(int l, const Vec3& p, Index3& c, Vec3& t) const;

    std::shared_ptr<const Hierarchy> hierarchy_;
    int max_level_ = 0;
    std::vector<RegularRegion> regions_;
    std::vector<ExplicitCell> cells_;
    std::vector<BoxStart> box_starts_;  // sorted by offset: value index -> level and box
    std::vector<Apex> apexes_;
    size_t folded_cubes_ = 0;
    std::vector<int> search_radius_;  // per level, in lattice cubes, for point location
    std::vector<Index3> cube_base_;   // per level: lowest lattice cube a cell can have
    // Built on first use by sample()/containing_cells() only.
    mutable std::vector<std::vector<CellKey>> lookup_;
    mutable Once lookup_once_;
    mutable std::shared_ptr<const DualBlocks> blocks_;
    mutable Once blocks_once_;
};

}  // namespace amrstitch
