#include "core/mesh.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unordered_map>

#include "core/hierarchy_error.h"
#include "core/trilinear.h"

namespace amrstitch {
namespace {

constexpr std::array<Index3, 8> kCornerOffset = {
    {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}}};

Index3 add(const Index3& a, const Index3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }

CellShape shape_of(const std::array<uint32_t, 8>& ids, bool all_real) {
    std::array<uint32_t, 8> s = ids;
    std::sort(s.begin(), s.end());
    const auto distinct = std::unique(s.begin(), s.end()) - s.begin();
    switch (distinct) {
        case 8:
            return all_real ? CellShape::DualHex : CellShape::Hexahedron;
        case 6:
            return CellShape::Prism;
        case 5:
            return CellShape::Pyramid;
        case 4:
            return CellShape::Tetrahedron;
        default:
            return CellShape::Other;
    }
}

int64_t total_cells(const std::vector<IndexBox>& boxes) {
    int64_t n = 0;
    for (const IndexBox& b : boxes) n += b.num_cells();
    return n;
}

// The six cube faces as (s, t) corner quadruples, ordered so that s, t and the direction
// towards the inside form a right-handed frame like the cube's (u, v, w).
constexpr int kSplitFaces[6][4] = {{0, 2, 4, 6}, {1, 5, 3, 7}, {0, 4, 1, 5},
                                   {2, 3, 6, 7}, {0, 1, 2, 3}, {4, 6, 5, 7}};

}  // namespace

Mesh::Mesh(std::shared_ptr<const Hierarchy> hierarchy, int max_level, int threads)
    : hierarchy_(std::move(hierarchy)) {
    if (!hierarchy_) throw std::invalid_argument("Mesh: hierarchy must not be None");
    const int finest = hierarchy_->num_levels() - 1;
    max_level_ = (max_level < 0 || max_level > finest) ? finest : max_level;
    if (max_level_ >= kMaxMeshLevels) {
        throw HierarchyError(hierarchy_->source() + ": " + std::to_string(max_level_ + 1) +
                             " levels; the mesh supports at most " +
                             std::to_string(kMaxMeshLevels) + " (pass max_level to use fewer)");
    }
    if (hierarchy_->num_cells() >= (size_t(1) << 31)) {
        throw HierarchyError(hierarchy_->source() +
                             ": more than 2^31 cells; vertex ids would overflow");
    }
    // Cells store their lattice cube as 32-bit offsets from the level's lowest cube (one
    // below its lowest box corner), so each level's boxes must span less than 2^31 cells.
    for (int l = 0; l <= max_level_; ++l) {
        const std::vector<IndexBox>& boxes = hierarchy_->level(l).boxes;
        Index3 lo = boxes[0].lo, hi = boxes[0].hi;
        for (const IndexBox& b : boxes) {
            for (int a = 0; a < 3; ++a) {
                lo[a] = std::min(lo[a], b.lo[a]);
                hi[a] = std::max(hi[a], b.hi[a]);
            }
        }
        for (int a = 0; a < 3; ++a) {
            if (hi[a] - lo[a] + 2 >= std::numeric_limits<int32_t>::max()) {
                throw HierarchyError(hierarchy_->source() + ": level " + std::to_string(l) +
                                     ": its boxes span " + std::to_string(hi[a] - lo[a] + 1) +
                                     " cells along axis " + std::to_string(a) +
                                     "; the mesh supports less than 2^31 per level");
            }
        }
        cube_base_.push_back({lo[0] - 1, lo[1] - 1, lo[2] - 1});
    }
    for (int l = 0; l <= max_level_; ++l) {
        const Level& lev = hierarchy_->level(l);
        for (size_t b = 0; b < lev.boxes.size(); ++b) {
            box_starts_.push_back({lev.offsets[b], l, static_cast<int32_t>(b)});
        }
    }
    std::sort(box_starts_.begin(), box_starts_.end(),
              [](const BoxStart& a, const BoxStart& b) { return a.offset < b.offset; });
    search_radius_.assign(static_cast<size_t>(max_level_ + 1), 1);
    lookup_.resize(static_cast<size_t>(max_level_ + 1));
    for (int l = 0; l <= max_level_; ++l) build_level(l, threads);
    if (regions_.empty() && cells_.empty()) {
        // Dual cells span between cell centres: a layer one cell thick has no volume.
        const IndexBox& d = hierarchy_->level(0).domain;
        std::string why = "its boxes share no 2x2x2 block of cell centres";
        for (int a = 0; a < 3; ++a) {
            if (d.extent(a) < 2) {
                why = std::string("the domain is one cell thick along ") + "xyz"[a] +
                      " (a 2D run stored as 3D? repeat its layer to give it a thickness)";
                break;
            }
        }
        throw HierarchyError(hierarchy_->source() +
                             ": the mesh is empty, nothing can be rendered: the dual cells span "
                             "between cell centres and " +
                             why);
    }
    cells_.shrink_to_fit();
    regions_.shrink_to_fit();
    apexes_.shrink_to_fit();
}

bool Mesh::covered(int l, const Index3& p) const {
    if (l >= max_level_) return false;
    const int64_t r = hierarchy_->level(l).ratio_to_finer;
    return hierarchy_->find(l + 1, {p[0] * r, p[1] * r, p[2] * r}).valid();
}

bool Mesh::representative(int l, const Index3& p, int& rep_level, CellRef& ref, Index3& rep_index,
                          int32_t& hint) const {
    if (!hierarchy_->level(l).domain.contains(p)) return false;
    Index3 q = p;
    for (int m = l - 1; m >= 0; --m) {
        const int64_t r = hierarchy_->level(m).ratio_to_finer;
        for (int a = 0; a < 3; ++a) q[a] = floor_div(q[a], r);
        ref = hierarchy_->find(m, q, m == l - 1 ? hint : -1);
        if (m == l - 1 && ref.valid()) hint = ref.box;
        if (ref.valid()) {
            rep_level = m;
            rep_index = q;
            return true;
        }
    }
    return false;
}

Mesh::CubeCorners Mesh::resolve(int l, const Index3& cube, bool need_covered, uint8_t own,
                                CornerHints* hints) const {
    CubeCorners out;
    const Level& lev = hierarchy_->level(l);
    // A cube's corners mostly lie in one box of level l, the others in one of l - 1.
    int32_t hint = -1, hint_below = -1;
    if (hints && hints->level == l) {
        hint = hints->own;
        hint_below = hints->below;
    }
    for (size_t c = 0; c < 8; ++c) {
        const Index3 p = add(cube, kCornerOffset[c]);
        if (!lev.domain.contains(p)) return out;
        out.ref[c] = own >> c & 1 ? hierarchy_->find(l, p, hint) : CellRef{};
        out.level[c] = l;
        out.index[c] = p;
        if (out.ref[c].valid()) {
            hint = out.ref[c].box;
            if (need_covered) out.any_covered = out.any_covered || covered(l, p);
        } else {
            out.all_real = false;
            if (!representative(l, p, out.level[c], out.ref[c], out.index[c], hint_below)) {
                return out;
            }
        }
    }
    if (hints) *hints = {l, hint, hint_below};
    out.valid = true;
    return out;
}

CellCorners Mesh::corners_from(const CubeCorners& r) const {
    CellCorners cc;
    for (size_t c = 0; c < 8; ++c) {
        cc.vertex[c] = static_cast<uint32_t>(r.ref[c].value_index);
        cc.value[c] = hierarchy_->value(r.ref[c].value_index);
        // The same expression as everywhere else a cell centre is needed (bit-identical).
        cc.position[c] = hierarchy_->cell_centre(r.level[c], r.index[c]);
    }
    return cc;
}

void Mesh::emit_shell_cube(int l, int b, const Index3& cube, ShellOut& out) const {
    // The box of the first real corner owns the cube, so each cube is emitted once.
    const Level& lev = hierarchy_->level(l);
    for (size_t c = 0; c < 8; ++c) {
        const Index3 p = add(cube, kCornerOffset[c]);
        if (!lev.domain.contains(p)) return;
        const CellRef ref = hierarchy_->find(l, p);
        if (ref.valid()) {
            if (ref.box != b) return;
            break;
        }
    }
    const CubeCorners r = resolve(l, cube, true);
    if (!r.valid) return;
    ExplicitCell cell;
    relative_cube(l, cube, cell.cube);  // in range: the constructor checked the level's span
    cell.level = static_cast<int8_t>(l);
    cell.own_corners = 0;
    for (size_t c = 0; c < 8; ++c) {
        if (r.level[c] == l) cell.own_corners |= static_cast<uint8_t>(1u << c);
    }
    cell.removed_at = r.any_covered ? l + 1 : kForever;
    const CellCorners cc = corners_from(r);  // resolved once above
    cell.shape = shape_of(cc.vertex, r.all_real);
    // How far representatives sit from their lattice points bounds the point-location search.
    double displacement = 0;
    for (size_t c = 0; c < 8; ++c) {
        const Vec3 lattice = hierarchy_->cell_centre(l, add(cube, kCornerOffset[c]));
        for (int a = 0; a < 3; ++a) {
            displacement =
                std::max(displacement, std::abs(cc.position[c][a] - lattice[a]) / lev.dx[a]);
        }
    }
    out.radius = std::max(out.radius, static_cast<int>(std::ceil(displacement)) + 1);
    if (cell.shape != CellShape::DualHex && folds(cc, l)) {
        emit_split(cell, cc, out);
    } else {
        out.cells.push_back(cell);
    }
}

bool Mesh::folds(const CellCorners& cc, int level) const {
    const Vec3& dx = hierarchy_->level(level).dx;
    const double tol = -1e-9 * dx[0] * dx[1] * dx[2];
    for (int k = 0; k <= 2; ++k)
        for (int j = 0; j <= 2; ++j)
            for (int i = 0; i <= 2; ++i) {
                const Vec3 t{0.5 * i, 0.5 * j, 0.5 * k};
                if (trilinear_jacobian(cc.position, t).det() < tol) return true;
            }
    return false;
}

void Mesh::emit_split(const ExplicitCell& cell, const CellCorners& cc, ShellOut& out) const {
    ++out.folded;
    const Index3 cube = cube_of(cell);
    std::vector<int> faces;
    for (int n = 0; n < 6; ++n) {
        std::array<uint32_t, 4> ids;
        for (size_t k = 0; k < 4; ++k) ids[k] = cc.vertex[static_cast<size_t>(kSplitFaces[n][k])];
        std::sort(ids.begin(), ids.end());
        if (std::unique(ids.begin(), ids.end()) - ids.begin() < 3) continue;  // no area
        faces.push_back(n);
    }
    // The apex must see every face from inside. Try points of the cube's own map and
    // keep the one whose worst piece has the largest Jacobian.
    const Vec3& dx = hierarchy_->level(cell.level).dx;
    const double unit = dx[0] * dx[1] * dx[2];
    auto worst_jacobian = [&](const Vec3& q) {
        double worst = std::numeric_limits<double>::infinity();
        for (int f : faces) {
            std::array<Vec3, 8> p;
            for (size_t n = 0; n < 4; ++n)
                p[n] = cc.position[static_cast<size_t>(kSplitFaces[f][n])];
            for (size_t n = 4; n < 8; ++n) p[n] = q;
            for (double h : {0.05, 0.5, 0.95})
                for (double t : {0.0, 0.5, 1.0})
                    for (double u : {0.0, 0.5, 1.0}) {
                        worst = std::min(worst, trilinear_jacobian(p, {u, t, h}).det() / unit);
                    }
        }
        return worst;
    };
    Vec3 best_t{0.5, 0.5, 0.5};
    double best = -std::numeric_limits<double>::infinity();
    for (int k = 1; k <= 7; ++k)
        for (int j = 1; j <= 7; ++j)
            for (int i = 1; i <= 7; ++i) {
                const Vec3 t{i / 8.0, j / 8.0, k / 8.0};
                const double score = worst_jacobian(trilinear_position(cc.position, t));
                if (score > best) {
                    best = score;
                    best_t = t;
                }
            }
    if (!(best > 0)) {
        throw HierarchyError(hierarchy_->source() + ": level " + std::to_string(cell.level) +
                             ": cannot build a valid stitch cell at lattice cube (" +
                             std::to_string(cube[0]) + "," + std::to_string(cube[1]) + "," +
                             std::to_string(cube[2]) + ")");
    }
    // Value and position of the apex come from the same trilinear weights, so a field
    // linear in space stays exactly linear.
    out.apexes.push_back(
        {trilinear_position(cc.position, best_t), trilinear_value(cc.value, best_t)});
    for (int f : faces) {
        ExplicitCell piece = cell;
        piece.apex = static_cast<int32_t>(out.apexes.size() - 1);  // Mesh::append offsets it
        piece.face = static_cast<uint8_t>(f);
        std::array<uint32_t, 4> ids;
        for (size_t k = 0; k < 4; ++k) ids[k] = cc.vertex[static_cast<size_t>(kSplitFaces[f][k])];
        std::sort(ids.begin(), ids.end());
        piece.shape = std::unique(ids.begin(), ids.end()) - ids.begin() == 4
                          ? CellShape::Pyramid
                          : CellShape::Tetrahedron;
        out.cells.push_back(piece);
    }
}

Vec3 Mesh::vertex_position(uint32_t v) const {
    const size_t n = hierarchy_->num_cells();
    if (v >= n) return apexes_[v - n].position;
    auto it = std::upper_bound(box_starts_.begin(), box_starts_.end(), size_t(v),
                               [](size_t x, const BoxStart& s) { return x < s.offset; });
    --it;
    const IndexBox& box = hierarchy_->level(it->level).boxes[static_cast<size_t>(it->box)];
    const int64_t off = static_cast<int64_t>(v - it->offset), nx = box.extent(0),
                  ny = box.extent(1);
    const Index3 p{box.lo[0] + off % nx, box.lo[1] + (off / nx) % ny, box.lo[2] + off / (nx * ny)};
    return hierarchy_->cell_centre(it->level, p);
}

double Mesh::vertex_value(uint32_t v) const {
    const size_t n = hierarchy_->num_cells();
    return v >= n ? apexes_[v - n].value : hierarchy_->value(v);
}

CellCorners Mesh::corners(const ExplicitCell& cell) const {
    CornerHints none;
    return corners(cell, none);
}

CellCorners Mesh::corners(const ExplicitCell& cell, CornerHints& hints) const {
    const CellCorners cube =
        corners_from(resolve(cell.level, cube_of(cell), false, cell.own_corners, &hints));
    if (!cell.split()) return cube;
    CellCorners out;
    for (size_t k = 0; k < 4; ++k) {
        const size_t c = static_cast<size_t>(kSplitFaces[cell.face][k]);
        out.vertex[k] = cube.vertex[c];
        out.position[k] = cube.position[c];
        out.value[k] = cube.value[c];
    }
    const Apex& apex = apexes_[static_cast<size_t>(cell.apex)];
    for (size_t k = 4; k < 8; ++k) {
        out.vertex[k] =
            static_cast<uint32_t>(hierarchy_->num_cells() + static_cast<size_t>(cell.apex));
        out.position[k] = apex.position;
        out.value[k] = apex.value;
    }
    return out;
}

bool Mesh::relative_cube(int l, const Index3& c, std::array<int32_t, 3>& out) const {
    const Index3& b = cube_base_[static_cast<size_t>(l)];
    for (int a = 0; a < 3; ++a) {
        const int64_t v = c[a] - b[a];
        if (v < 0 || v > std::numeric_limits<int32_t>::max()) return false;
        out[static_cast<size_t>(a)] = static_cast<int32_t>(v);
    }
    return true;
}

namespace {
bool key_less(const std::array<int32_t, 3>& a, const std::array<int32_t, 3>& b) {
    if (a[2] != b[2]) return a[2] < b[2];
    if (a[1] != b[1]) return a[1] < b[1];
    return a[0] < b[0];
}
}  // namespace

const std::vector<Mesh::CellKey>& Mesh::lookup(int l) const {
    // Built whole into a local first: nothing here throws but bad_alloc, and if that
    // happens the next caller starts again from scratch (Once lets it propagate).
    lookup_once_.run([this] {
        std::vector<std::vector<CellKey>> keys(lookup_.size());
        for (size_t n = 0; n < cells_.size(); ++n) {
            const ExplicitCell& cell = cells_[n];
            if (cell.removed_at != kForever) continue;
            keys[static_cast<size_t>(cell.level)].push_back({cell.cube, static_cast<uint32_t>(n)});
        }
        for (auto& v : keys) {
            std::sort(v.begin(), v.end(),
                      [](const CellKey& a, const CellKey& b) { return key_less(a.cube, b.cube); });
        }
        lookup_.swap(keys);
    });
    return lookup_[static_cast<size_t>(l)];
}

bool Mesh::regular_cube(int l, const Index3& c, int& box) const {
    const CellRef ref = hierarchy_->find(l, c);
    if (!ref.valid()) return false;
    const IndexBox& b = hierarchy_->level(l).boxes[static_cast<size_t>(ref.box)];
    if (!b.contains(add(c, {1, 1, 1}))) return false;
    for (const Index3& o : kCornerOffset) {
        if (covered(l, add(c, o))) return false;
    }
    box = ref.box;
    return true;
}

// Searches the explicit cells of level l near p. Returns the number of cells holding p
// (stops at the first unless count_all) and writes the value of the first.
int Mesh::locate_explicit(int l, const Vec3& p, double* value, bool count_all, double tol) const {
    Index3 c0;
    Vec3 t0;
    lattice_position(l, p, c0, t0);
    const std::vector<CellKey>& keys = lookup(l);
    const int r = search_radius_[static_cast<size_t>(l)];
    int found = 0;
    for (int64_t k = c0[2] - r; k <= c0[2] + r; ++k)
        for (int64_t j = c0[1] - r; j <= c0[1] + r; ++j)
            for (int64_t i = c0[0] - r; i <= c0[0] + r; ++i) {
                std::array<int32_t, 3> key;
                if (!relative_cube(l, {i, j, k}, key)) continue;
                auto it = std::lower_bound(keys.begin(), keys.end(), key,
                                           [](const CellKey& a, const std::array<int32_t, 3>& kk) {
                                               return key_less(a.cube, kk);
                                           });
                // A split cube has several pieces under one key.
                for (; it != keys.end() && it->cube == key; ++it) {
                    const CellCorners cc = corners(cells_[it->cell]);
                    Vec3 t{0.5, 0.5, 0.5};
                    if (!locate_in_cell(cc.position, p, t, tol)) continue;
                    if (found == 0 && value) {
                        for (double& x : t) x = std::min(1.0, std::max(0.0, x));
                        *value = trilinear_value(cc.value, t);
                    }
                    ++found;
                    if (!count_all) return found;
                }
            }
    return found;
}

namespace {
// Every cell lies within |x| < 2^53 frame units (HierarchyBuilder checks it); points
// beyond 2^60, or NaN, are outside, and their lattice index would not fit in int64.
bool far_outside(const Vec3& p) {
    for (double x : p) {
        if (!(std::abs(x) < 1.152921504606847e18)) return true;
    }
    return false;
}
}  // namespace

void Mesh::lattice_position(int l, const Vec3& p, Index3& c, Vec3& t) const {
    // Frame 0 is the low corner of index frame_lo (the domain's unless a brick set it),
    // so p / dx - 0.5 is small and precise; that (possibly huge) index is added as an
    // integer.
    const Level& lev = hierarchy_->level(l);
    for (int a = 0; a < 3; ++a) {
        const double x = p[a] / lev.dx[a] - 0.5;
        const double f = std::floor(x);
        c[a] = lev.frame_lo[a] + static_cast<int64_t>(f);
        t[a] = x - f;
    }
}

double Mesh::sample(const Vec3& p, int* level) const {
    if (level) *level = -1;
    if (far_outside(p)) return std::numeric_limits<double>::quiet_NaN();
    for (int l = max_level_; l >= 0; --l) {
        if (level) *level = l;
        const Level& lev = hierarchy_->level(l);
        Index3 c;
        Vec3 t;
        lattice_position(l, p, c, t);
        // A point on a lattice plane belongs to the cubes on both sides; the one below may
        // be the only one there (the outermost cell centres of a box).
        int on_plane = 0;
        for (int a = 0; a < 3; ++a) on_plane |= (t[a] < 1e-9) << a;
        for (int variant = 0; variant < 8; ++variant) {
            if ((variant & on_plane) != variant) continue;
            Index3 cv = c;
            Vec3 tv = t;
            for (int a = 0; a < 3; ++a) {
                if (variant & (1 << a)) {
                    cv[a] -= 1;
                    tv[a] = std::min(1.0, tv[a] + 1.0);
                }
            }
            int box = -1;
            if (!regular_cube(l, cv, box)) continue;
            const IndexBox& b = lev.boxes[static_cast<size_t>(box)];
            const BoxValues data = hierarchy_->box_values(l, box);
            std::array<double, 8> v;
            for (size_t n = 0; n < 8; ++n) v[n] = data[b.flat_offset(add(cv, kCornerOffset[n]))];
            return trilinear_value(v, tv);
        }
        double value = 0;
        if (locate_explicit(l, p, &value, false) > 0) return value;
    }
    if (level) *level = -1;
    return std::numeric_limits<double>::quiet_NaN();
}

bool Mesh::holds(const Vec3& p, int min_level) const {
    if (far_outside(p)) return false;
    for (int l = max_level_; l >= min_level; --l) {
        Index3 c;
        Vec3 t;
        lattice_position(l, p, c, t);
        int box = -1;
        if (regular_cube(l, c, box)) return true;
        if (locate_explicit(l, p, nullptr, false, -1e-9) > 0) return true;
    }
    return false;
}

int Mesh::containing_cells(const Vec3& p) const {
    if (far_outside(p)) return 0;
    int count = 0;
    for (int l = max_level_; l >= 0; --l) {
        Index3 c;
        Vec3 t;
        lattice_position(l, p, c, t);
        int box = -1;
        if (regular_cube(l, c, box)) ++count;
        count += locate_explicit(l, p, nullptr, true);
    }
    return count;
}

CellCounts Mesh::counts() const {
    CellCounts n;
    n.folded_cubes_split = folded_cubes_;
    for (const RegularRegion& r : regions_) {
        n.dual_hexahedra += static_cast<size_t>(r.cubes.num_cells() - total_cells(r.holes));
    }
    for (const ExplicitCell& c : cells_) {
        if (c.removed_at != kForever) continue;
        switch (c.shape) {
            case CellShape::DualHex:
                ++n.dual_hexahedra;
                break;
            case CellShape::Hexahedron:
                ++n.hexahedra;
                break;
            case CellShape::Prism:
                ++n.prisms;
                break;
            case CellShape::Pyramid:
                ++n.pyramids;
                break;
            case CellShape::Tetrahedron:
                ++n.tetrahedra;
                break;
            case CellShape::Other:
                ++n.other;
                break;
        }
    }
    return n;
}

double Mesh::volume() const {
    long double v = 0;  // many small terms: keep the sum exact to ~1e-15
    for (const RegularRegion& r : regions_) {
        const Vec3& dx = hierarchy_->level(r.level).dx;
        v +=
            static_cast<double>(r.cubes.num_cells() - total_cells(r.holes)) * dx[0] * dx[1] * dx[2];
    }
    // det J of a trilinear map has degree <= 2 per parameter: 2-point Gauss is exact.
    const double g[2] = {0.5 - 0.5 / std::sqrt(3.0), 0.5 + 0.5 / std::sqrt(3.0)};
    CornerHints hints;
    for (const ExplicitCell& c : cells_) {
        if (c.removed_at != kForever) continue;
        const CellCorners cc = corners(c, hints);
        for (double w : g)
            for (double vv : g)
                for (double u : g) v += 0.125 * trilinear_jacobian(cc.position, {u, vv, w}).det();
    }
    return static_cast<double>(v);
}

std::array<double, 2> Mesh::jacobian_range(bool boundary) const {
    const double s = 0.5 * std::sqrt(0.6);
    const std::vector<double> g = boundary ? std::vector<double>{0.0, 0.25, 0.5, 0.75, 1.0}
                                           : std::vector<double>{0.5 - s, 0.5, 0.5 + s};
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    CornerHints hints;
    for (const ExplicitCell& c : cells_) {
        if (c.removed_at != kForever) continue;
        const CellCorners cc = corners(c, hints);
        const Vec3& dx = hierarchy_->level(c.level).dx;
        const double unit = dx[0] * dx[1] * dx[2];
        for (double w : g)
            for (double v : g)
                for (double u : g) {
                    const double d = trilinear_jacobian(cc.position, {u, v, w}).det() / unit;
                    lo = std::min(lo, d);
                    hi = std::max(hi, d);
                }
    }
    return {lo, hi};
}

size_t Mesh::memory_bytes() const {
    size_t bytes = sizeof(Mesh) + regions_.capacity() * sizeof(RegularRegion) +
                   cells_.capacity() * sizeof(ExplicitCell) +
                   box_starts_.capacity() * sizeof(BoxStart) + apexes_.capacity() * sizeof(Apex) +
                   search_radius_.capacity() * sizeof(int);
    for (const RegularRegion& r : regions_) bytes += r.holes.capacity() * sizeof(IndexBox);
    for (const auto& v : lookup_) bytes += v.capacity() * sizeof(CellKey);
    return bytes;
}

}  // namespace amrstitch
