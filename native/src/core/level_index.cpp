#include "core/level_index.h"

#include <algorithm>
#include <cmath>

namespace amrstitch {

LevelIndex::LevelIndex(const std::vector<IndexBox>& boxes) : boxes_(boxes) {
    if (boxes_.empty()) return;
    bounds_ = boxes_[0];
    double mean_extent = 0.0;
    for (const IndexBox& b : boxes_) {
        for (int a = 0; a < 3; ++a) {
            bounds_.lo[a] = std::min(bounds_.lo[a], b.lo[a]);
            bounds_.hi[a] = std::max(bounds_.hi[a], b.hi[a]);
            mean_extent += static_cast<double>(b.extent(a));
        }
    }
    mean_extent /= 3.0 * static_cast<double>(boxes_.size());
    // Bins about the size of a typical box (a power of two), never more than ~8 per box.
    int64_t size = 1;
    while (size * 2 <= static_cast<int64_t>(mean_extent)) {
        size *= 2;
        ++bin_shift_;
    }
    for (;;) {
        // In double: boxes far apart (extents up to 2^53) make the product overflow int64.
        double total = 1;
        for (int a = 0; a < 3; ++a) {
            bins_[a] = (bounds_.extent(a) + size - 1) / size;
            total *= static_cast<double>(bins_[a]);
        }
        if (total <= static_cast<double>(8 * boxes_.size() + 64)) break;
        size *= 2;
        ++bin_shift_;
    }
    const int64_t nbins = bins_[0] * bins_[1] * bins_[2];
    std::vector<uint32_t> counts(static_cast<size_t>(nbins) + 1, 0);
    auto for_bins = [&](const IndexBox& b, auto&& fn) {
        Index3 blo, bhi;
        for (int a = 0; a < 3; ++a) {
            blo[a] = (b.lo[a] - bounds_.lo[a]) >> bin_shift_;
            bhi[a] = (b.hi[a] - bounds_.lo[a]) >> bin_shift_;
        }
        for (int64_t k = blo[2]; k <= bhi[2]; ++k)
            for (int64_t j = blo[1]; j <= bhi[1]; ++j)
                for (int64_t i = blo[0]; i <= bhi[0]; ++i) fn(bin_of({i, j, k}));
    };
    for (const IndexBox& b : boxes_) for_bins(b, [&](int64_t bin) { ++counts[bin + 1]; });
    for (size_t i = 1; i < counts.size(); ++i) counts[i] += counts[i - 1];
    bin_start_ = counts;
    bin_boxes_.resize(counts.back());
    std::vector<uint32_t> fill(counts.begin(), counts.end() - 1);
    for (size_t n = 0; n < boxes_.size(); ++n) {
        for_bins(boxes_[n],
                 [&](int64_t bin) { bin_boxes_[fill[bin]++] = static_cast<int32_t>(n); });
    }
}

int32_t LevelIndex::find(const Index3& p) const {
    if (boxes_.empty() || !bounds_.contains(p)) return -1;
    Index3 bin;
    for (int a = 0; a < 3; ++a) bin[a] = (p[a] - bounds_.lo[a]) >> bin_shift_;
    const int64_t b = bin_of(bin);
    for (uint32_t n = bin_start_[b]; n < bin_start_[b + 1]; ++n) {
        if (boxes_[bin_boxes_[n]].contains(p)) return bin_boxes_[n];
    }
    return -1;
}

void LevelIndex::query(const IndexBox& region, std::vector<int32_t>& out) const {
    if (boxes_.empty()) return;
    IndexBox r = region.intersection(bounds_);
    if (r.empty()) return;
    Index3 blo, bhi;
    for (int a = 0; a < 3; ++a) {
        blo[a] = (r.lo[a] - bounds_.lo[a]) >> bin_shift_;
        bhi[a] = (r.hi[a] - bounds_.lo[a]) >> bin_shift_;
    }
    const size_t first = out.size();
    for (int64_t k = blo[2]; k <= bhi[2]; ++k)
        for (int64_t j = blo[1]; j <= bhi[1]; ++j)
            for (int64_t i = blo[0]; i <= bhi[0]; ++i) {
                const int64_t b = bin_of({i, j, k});
                for (uint32_t n = bin_start_[b]; n < bin_start_[b + 1]; ++n) {
                    if (!boxes_[bin_boxes_[n]].intersection(r).empty()) {
                        out.push_back(bin_boxes_[n]);
                    }
                }
            }
    std::sort(out.begin() + static_cast<std::ptrdiff_t>(first), out.end());
    out.erase(std::unique(out.begin() + static_cast<std::ptrdiff_t>(first), out.end()), out.end());
}

size_t LevelIndex::memory_bytes() const {
    return boxes_.size() * sizeof(IndexBox) + bin_start_.size() * sizeof(uint32_t) +
           bin_boxes_.size() * sizeof(int32_t);
}

}  // namespace amrstitch
