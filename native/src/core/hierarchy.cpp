#include "core/hierarchy.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/hierarchy_error.h"

namespace amrstitch {

BoxValues Hierarchy::box_values(int l, int b) const {
    const size_t offset = level(l).offsets[static_cast<size_t>(b)];
    BoxValues v;
    if (storage_ == ValueStorage::Float32) {
        v.f32 = values32_.data() + offset;
    } else {
        v.f64 = values_.data() + offset;
    }
    return v;
}

CellRef Hierarchy::find(int l, const Index3& p) const { return find(l, p, -1); }

CellRef Hierarchy::find(int l, const Index3& p, int32_t hint) const {
    const Level& lev = level(l);
    // Boxes of a level are disjoint: a box that holds p is the box.
    const int32_t b =
        hint >= 0 && lev.boxes[static_cast<size_t>(hint)].contains(p) ? hint : lev.index.find(p);
    if (b < 0) return {};
    const size_t bi = static_cast<size_t>(b);
    return {b, lev.offsets[bi] + static_cast<size_t>(lev.boxes[bi].flat_offset(p))};
}

size_t Hierarchy::memory_bytes() const {
    size_t bytes = values_.capacity() * sizeof(double) + values32_.capacity() * sizeof(float) +
                   sizeof(Hierarchy);
    for (const Level& lev : levels_) {
        bytes += lev.boxes.capacity() * sizeof(IndexBox) + lev.offsets.capacity() * sizeof(size_t) +
                 lev.index.memory_bytes();
    }
    return bytes;
}

HierarchyBuilder::HierarchyBuilder(const Vec3& origin, const Vec3& dx0,
                                   const std::vector<int64_t>& ratios, const IndexBox& domain0,
                                   HierarchyInfo info, ValueStorage storage)
    : h_(std::make_unique<Hierarchy>()), ratios_(ratios), dx0_(dx0) {
    h_->storage_ = storage;
    h_->world_origin_ = origin;
    h_->info_ = std::move(info);
    for (int a = 0; a < 3; ++a) {
        if (!(dx0[a] > 0.0) || !std::isfinite(dx0[a]) || !std::isfinite(origin[a])) {
            throw HierarchyError(h_->info_.source +
                                 ": cell size and origin must be finite, dx > 0");
        }
    }
    for (size_t l = 0; l < ratios_.size(); ++l) {
        if (ratios_[l] < 2) {
            std::ostringstream s;
            s << h_->info_.source << ": level " << l << ": refinement ratio " << ratios_[l]
              << " is not an integer >= 2";
            throw HierarchyError(s.str());
        }
    }
    // Corners first: even empty() computes extents, which overflow beyond +-2^62.
    for (int a = 0; a < 3; ++a) {
        if (domain0.lo[a] < -kMaxIndex || domain0.lo[a] > kMaxIndex || domain0.hi[a] < -kMaxIndex ||
            domain0.hi[a] > kMaxIndex) {
            throw HierarchyError(h_->info_.source + ": domain " + to_string(domain0) +
                                 " has indices beyond +-2^60");
        }
    }
    Level l0;
    l0.dx = dx0;
    l0.world_dx = dx0;
    l0.domain = domain0;
    h_->levels_.push_back(l0);
}

std::string HierarchyBuilder::where(int level, int box) const {
    std::ostringstream s;
    s << h_->info_.source << ": level " << level;
    if (box >= 0) {
        s << " box " << box << " "
          << to_string(h_->levels_[static_cast<size_t>(level)].boxes[static_cast<size_t>(box)]);
    }
    return s.str();
}

size_t HierarchyBuilder::reserve_box(int level, const IndexBox& box) {
    if (level < 0 || level > 64) {
        throw HierarchyError(h_->info_.source + ": level " + std::to_string(level) +
                             " out of range");
    }
    auto box_error = [&](const std::string& what) {
        return HierarchyError(
            h_->info_.source + ": level " + std::to_string(level) + " box " +
            std::to_string(level < static_cast<int>(h_->levels_.size())
                               ? h_->levels_[static_cast<size_t>(level)].boxes.size()
                               : 0) +
            " " + to_string(box) + ": " + what);
    };
    for (int a = 0; a < 3; ++a) {
        // Checked before any arithmetic on the corners (extents, refinement) can overflow.
        if (box.lo[a] < -kMaxIndex || box.lo[a] > kMaxIndex || box.hi[a] < -kMaxIndex ||
            box.hi[a] > kMaxIndex) {
            throw box_error("indices beyond +-2^60 are not supported");
        }
    }
    if (box.empty()) throw box_error("empty box (hi < lo)");
    const double cells = static_cast<double>(box.extent(0)) * static_cast<double>(box.extent(1)) *
                         static_cast<double>(box.extent(2));
    if (cells > static_cast<double>(int64_t(1) << 40)) {
        throw box_error("implausibly large (" + std::to_string(cells) + " cells)");
    }
    while (h_->levels_.size() <= static_cast<size_t>(level)) {
        const size_t l = h_->levels_.size();
        if (l - 1 >= ratios_.size()) {
            throw HierarchyError(h_->info_.source + ": level " + std::to_string(l) +
                                 " has boxes but no refinement ratio is given for it");
        }
        const Level& coarse = h_->levels_.back();
        Level fine;
        const double r = static_cast<double>(ratios_[l - 1]);
        fine.world_dx = {coarse.world_dx[0] / r, coarse.world_dx[1] / r, coarse.world_dx[2] / r};
        h_->levels_.push_back(fine);
    }
    Level& lev = h_->levels_[static_cast<size_t>(level)];
    const size_t offset = h_->num_cells();
    const size_t end = offset + static_cast<size_t>(box.num_cells());
    lev.boxes.push_back(box);
    lev.offsets.push_back(offset);
    if (h_->storage_ == ValueStorage::Float32) {
        h_->values32_.resize(end);
    } else {
        h_->values_.resize(end);
    }
    return offset;
}

template <typename T>
void HierarchyBuilder::copy_box(int level, const IndexBox& box, const T* data,
                                const Index3& strides) {
    const size_t offset = reserve_box(level, box);
    const int64_t nx = box.extent(0), ny = box.extent(1), nz = box.extent(2);
    const bool to_float = h_->storage_ == ValueStorage::Float32;
    double* out64 = to_float ? nullptr : h_->values_.data() + offset;
    float* out32 = to_float ? h_->values32_.data() + offset : nullptr;
    constexpr double kFloatMax = static_cast<double>(std::numeric_limits<float>::max());
    for (int64_t k = 0; k < nz; ++k)
        for (int64_t j = 0; j < ny; ++j) {
            const T* row = data + j * strides[1] + k * strides[2];
            const int64_t at = nx * (j + ny * k);
            if (!to_float) {
                for (int64_t i = 0; i < nx; ++i)
                    out64[at + i] = static_cast<double>(row[i * strides[0]]);
                continue;
            }
            for (int64_t i = 0; i < nx; ++i) {
                const double x = static_cast<double>(row[i * strides[0]]);
                // Beyond the largest float a value would round to an infinity: the file's
                // data, not an infinity, so say which.
                if (std::isfinite(x) && std::abs(x) > kFloatMax) {
                    const int b =
                        static_cast<int>(h_->levels_[static_cast<size_t>(level)].boxes.size()) - 1;
                    std::ostringstream s;
                    s << where(level, b) << ": value " << x
                      << " is beyond float32's range (3.4e38); load it with float64 storage";
                    throw HierarchyError(s.str());
                }
                out32[at + i] = static_cast<float>(x);
            }
        }
}

void HierarchyBuilder::reserve(size_t cells) {
    // Bounded like a box (add_box refuses more than 2^40 cells in one).
    cells = std::min(cells, size_t(1) << 40);
    if (h_->storage_ == ValueStorage::Float32) {
        h_->values32_.reserve(cells);
    } else {
        h_->values_.reserve(cells);
    }
}

void HierarchyBuilder::add_box(int level, const IndexBox& box, const double* data,
                               const Index3& strides) {
    copy_box(level, box, data, strides);
}

void HierarchyBuilder::add_box(int level, const IndexBox& box, const float* data,
                               const Index3& strides) {
    copy_box(level, box, data, strides);
}

static int64_t covered_cells(const Level& lev, const IndexBox& region) {
    std::vector<int32_t> hits;
    lev.index.query(region, hits);
    int64_t n = 0;
    for (int32_t b : hits) n += lev.boxes[static_cast<size_t>(b)].intersection(region).num_cells();
    return n;
}

void HierarchyBuilder::validate_level(int l) const {
    const Level& lev = h_->levels_[static_cast<size_t>(l)];
    if (lev.boxes.empty()) throw HierarchyError(where(l, -1) + ": level has no boxes");
    std::vector<int32_t> hits;
    for (size_t b = 0; b < lev.boxes.size(); ++b) {
        const IndexBox& box = lev.boxes[b];
        if (!lev.domain.contains(box)) {
            throw HierarchyError(where(l, static_cast<int>(b)) + ": outside the domain " +
                                 to_string(lev.domain));
        }
        hits.clear();
        lev.index.query(box, hits);
        for (int32_t o : hits) {
            if (static_cast<size_t>(o) != b) {
                throw HierarchyError(where(l, static_cast<int>(b)) + ": overlaps box " +
                                     std::to_string(o) + " " +
                                     to_string(lev.boxes[static_cast<size_t>(o)]));
            }
        }
    }
}

void HierarchyBuilder::validate_nesting(int l) const {
    const Level& fine = h_->levels_[static_cast<size_t>(l)];
    const Level& coarse = h_->levels_[static_cast<size_t>(l - 1)];
    const int64_t r = coarse.ratio_to_finer;
    for (size_t b = 0; b < fine.boxes.size(); ++b) {
        const IndexBox& box = fine.boxes[b];
        if (!box.aligned_to(r)) {
            throw HierarchyError(where(l, static_cast<int>(b)) +
                                 ": not aligned to the coarse cells of level " +
                                 std::to_string(l - 1) + " (ratio " + std::to_string(r) + ")");
        }
        const IndexBox under = box.coarsened(r);
        if (covered_cells(coarse, under) != under.num_cells()) {
            throw HierarchyError(where(l, static_cast<int>(b)) +
                                 ": not inside the boxes of level " + std::to_string(l - 1));
        }
        const IndexBox buffer = under.grown(1).intersection(coarse.domain);
        if (covered_cells(coarse, buffer) != buffer.num_cells()) {
            throw HierarchyError(where(l, static_cast<int>(b)) + ": not properly nested: level " +
                                 std::to_string(l - 1) +
                                 " must extend one coarse cell beyond it (except at the domain "
                                 "boundary)");
        }
    }
}

template <typename T>
void HierarchyBuilder::validate_values(const std::vector<T>& values) {
    double vmin = std::numeric_limits<double>::infinity();
    double vmax = -vmin;
    for (int l = 0; l < h_->num_levels(); ++l) {
        const Level& lev = h_->levels_[static_cast<size_t>(l)];
        for (size_t b = 0; b < lev.boxes.size(); ++b) {
            const T* v = values.data() + lev.offsets[b];
            const int64_t n = lev.boxes[b].num_cells();
            for (int64_t i = 0; i < n; ++i) {
                const double x = static_cast<double>(v[i]);
                if (std::isnan(x)) continue;  // NaN means "no data"
                if (std::isinf(x)) {
                    throw HierarchyError(where(l, static_cast<int>(b)) +
                                         ": infinite value (NaN is accepted as 'no data', "
                                         "infinities are not)");
                }
                vmin = x < vmin ? x : vmin;
                vmax = x > vmax ? x : vmax;
            }
        }
    }
    if (vmin > vmax) vmin = vmax = std::numeric_limits<double>::quiet_NaN();
    h_->vmin_ = vmin;
    h_->vmax_ = vmax;
}

void HierarchyBuilder::make_frame() {
    std::vector<Level>& levels = h_->levels_;
    const size_t finest = levels.size() - 1;
    // below[l]: product of the ratios from level l to the finest level.
    std::vector<double> below(levels.size(), 1.0);
    for (size_t l = finest; l-- > 0;) {
        below[l] = below[l + 1] * static_cast<double>(ratios_[l]);
        if (below[l] > kMaxLattice) {
            throw HierarchyError(h_->info_.source + ": the refinement ratios of levels " +
                                 std::to_string(l) + " to " + std::to_string(finest) +
                                 " multiply to more than 2^52; cell positions could not be "
                                 "represented exactly");
        }
    }
    const double scale = dx0_[0] / below[0];
    if (!std::isnormal(scale)) {
        throw HierarchyError(h_->info_.source +
                             ": the finest cell size (level-0 dx / product of the ratios) "
                             "underflows double precision");
    }
    Vec3 aspect;
    for (int a = 0; a < 3; ++a) {
        aspect[a] = dx0_[a] / dx0_[0];
        if (!std::isnormal(aspect[a]) || aspect[a] > 1e100 || aspect[a] < 1e-100) {
            throw HierarchyError(h_->info_.source +
                                 ": cell sizes along x, y and z differ by more than 1e100");
        }
    }
    h_->frame_scale_ = scale;
    for (size_t l = 0; l < levels.size(); ++l) {
        for (int a = 0; a < 3; ++a) levels[l].dx[a] = a == 0 ? below[l] : below[l] * aspect[a];
    }
    // Exact (an integer below 2^52, check_lattice_range) for isotropic cells.
    const Index3 corner = has_frame_corner_ ? frame_corner_ : levels[0].domain.lo;
    for (int a = 0; a < 3; ++a) {
        const double lo = static_cast<double>(corner[a]);
        h_->origin_[a] = -lo * levels[0].dx[a];
        h_->world_corner_[a] = h_->world_origin_[a] + lo * dx0_[a];
    }
    Index3 lo = corner;
    for (size_t l = 0; l < levels.size(); ++l) {
        levels[l].frame_lo = lo;
        if (l + 1 < levels.size()) {
            for (int a = 0; a < 3; ++a) lo[a] *= ratios_[l];
        }
    }
}

void HierarchyBuilder::check_lattice_range() const {
    // Lattice coordinates (index + 0.5) * frame dx must be exact doubles: the frame dx is an
    // integer (times the aspect), so |index| * product of ratios below 2^52 suffices. This
    // also keeps every index product (refined(), p * ratio) far from int64 overflow.
    const std::vector<Level>& levels = h_->levels_;
    auto too_far = [&](const IndexBox& b, size_t l) {
        double below = levels[l].dx[0];
        for (int a = 0; a < 3; ++a) {
            const double m = std::max(std::abs(static_cast<double>(b.lo[a])),
                                      std::abs(static_cast<double>(b.hi[a]) + 1.0));
            if ((m + 1.0) * below > kMaxLattice) return true;
        }
        return false;
    };
    const char* why =
        " lies too far from index 0: its indices times the refinement ratios down to the finest "
        "level exceed 2^52, where cell positions are no longer exact in double precision";
    if (too_far(levels[0].domain, 0)) {
        throw HierarchyError(h_->info_.source + ": the domain " + to_string(levels[0].domain) +
                             why);
    }
    for (size_t l = 0; l < levels.size(); ++l) {
        for (size_t b = 0; b < levels[l].boxes.size(); ++b) {
            if (too_far(levels[l].boxes[b], l)) {
                throw HierarchyError(where(static_cast<int>(l), static_cast<int>(b)) + why);
            }
        }
    }
}

std::shared_ptr<Hierarchy> HierarchyBuilder::finish() {
    if (!h_) throw HierarchyError("hierarchy already finished");
    std::vector<Level>& levels = h_->levels_;
    if (levels[0].boxes.empty()) throw HierarchyError(h_->info_.source + ": level 0 has no boxes");
    if (levels[0].domain.empty()) {
        IndexBox bb = levels[0].boxes[0];
        for (const IndexBox& b : levels[0].boxes) {
            for (int a = 0; a < 3; ++a) {
                bb.lo[a] = std::min(bb.lo[a], b.lo[a]);
                bb.hi[a] = std::max(bb.hi[a], b.hi[a]);
            }
        }
        levels[0].domain = bb;
    }
    make_frame();
    check_lattice_range();
    for (size_t l = 0; l < levels.size(); ++l) {
        levels[l].ratio_to_finer = l + 1 < levels.size() ? ratios_[l] : 0;
        if (l > 0) levels[l].domain = levels[l - 1].domain.refined(ratios_[l - 1]);
        levels[l].index = LevelIndex(levels[l].boxes);
    }
    for (int l = 0; l < h_->num_levels(); ++l) {
        validate_level(l);
        if (l > 0) validate_nesting(l);
    }
    if (h_->storage_ == ValueStorage::Float32) {
        validate_values(h_->values32_);
    } else {
        validate_values(h_->values_);
    }
    std::shared_ptr<Hierarchy> out(h_.release());
    return out;
}

}  // namespace amrstitch
