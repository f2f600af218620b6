#include "core/hierarchy.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "core/hierarchy_error.h"

namespace amrstitch {

const double* Hierarchy::box_data(int l, int b) const {
    return values_.data() + level(l).offsets[static_cast<size_t>(b)];
}

CellRef Hierarchy::find(int l, const Index3& p) const {
    const Level& lev = level(l);
    const int32_t b = lev.index.find(p);
    if (b < 0) return {};
    const size_t bi = static_cast<size_t>(b);
    return {b, lev.offsets[bi] + static_cast<size_t>(lev.boxes[bi].flat_offset(p))};
}

size_t Hierarchy::memory_bytes() const {
    size_t bytes = values_.capacity() * sizeof(double) + sizeof(Hierarchy);
    for (const Level& lev : levels_) {
        bytes += lev.boxes.capacity() * sizeof(IndexBox) + lev.offsets.capacity() * sizeof(size_t) +
                 lev.index.memory_bytes();
    }
    return bytes;
}

HierarchyBuilder::HierarchyBuilder(const Vec3& origin, const Vec3& dx0,
                                   const std::vector<int64_t>& ratios, const IndexBox& domain0,
                                   HierarchyInfo info)
    : h_(std::make_unique<Hierarchy>()), ratios_(ratios) {
    h_->origin_ = origin;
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
    Level l0;
    l0.dx = dx0;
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

double* HierarchyBuilder::add_box_uninitialised(int level, const IndexBox& box) {
    if (level < 0 || level > 64) {
        throw HierarchyError(h_->info_.source + ": level " + std::to_string(level) +
                             " out of range");
    }
    if (box.empty()) {
        throw HierarchyError(h_->info_.source + ": level " + std::to_string(level) +
                             ": empty box " + to_string(box));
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
        fine.dx = {coarse.dx[0] / r, coarse.dx[1] / r, coarse.dx[2] / r};
        h_->levels_.push_back(fine);
    }
    Level& lev = h_->levels_[static_cast<size_t>(level)];
    const size_t offset = h_->values_.size();
    const int64_t n = box.num_cells();
    if (n > int64_t(1) << 40) {
        throw HierarchyError(h_->info_.source + ": level " + std::to_string(level) + ": box " +
                             to_string(box) + " is implausibly large");
    }
    lev.boxes.push_back(box);
    lev.offsets.push_back(offset);
    h_->values_.resize(offset + static_cast<size_t>(n));
    return h_->values_.data() + offset;
}

void HierarchyBuilder::add_box(int level, const IndexBox& box, const double* data,
                               const Index3& strides) {
    double* out = add_box_uninitialised(level, box);
    const int64_t nx = box.extent(0), ny = box.extent(1), nz = box.extent(2);
    for (int64_t k = 0; k < nz; ++k)
        for (int64_t j = 0; j < ny; ++j) {
            const double* row = data + j * strides[1] + k * strides[2];
            double* dst = out + nx * (j + ny * k);
            for (int64_t i = 0; i < nx; ++i) dst[i] = row[i * strides[0]];
        }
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

void HierarchyBuilder::validate_values() {
    double vmin = std::numeric_limits<double>::infinity();
    double vmax = -vmin;
    for (int l = 0; l < h_->num_levels(); ++l) {
        const Level& lev = h_->levels_[static_cast<size_t>(l)];
        for (size_t b = 0; b < lev.boxes.size(); ++b) {
            const double* v = h_->values_.data() + lev.offsets[b];
            const int64_t n = lev.boxes[b].num_cells();
            for (int64_t i = 0; i < n; ++i) {
                const double x = v[i];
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
    for (size_t l = 0; l < levels.size(); ++l) {
        levels[l].ratio_to_finer = l + 1 < levels.size() ? ratios_[l] : 0;
        if (l > 0) levels[l].domain = levels[l - 1].domain.refined(ratios_[l - 1]);
        levels[l].index = LevelIndex(levels[l].boxes);
    }
    for (int l = 0; l < h_->num_levels(); ++l) {
        validate_level(l);
        if (l > 0) validate_nesting(l);
    }
    validate_values();
    std::shared_ptr<Hierarchy> out(h_.release());
    return out;
}

}  // namespace amrstitch
