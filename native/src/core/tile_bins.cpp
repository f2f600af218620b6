#include "core/tile_bins.h"

#include <algorithm>

namespace amrstitch {

TileGrid::TileGrid(int w, int h, int tile_size)
    : width(w),
      height(h),
      size(tile_size),
      nx((w + tile_size - 1) / tile_size),
      ny((h + tile_size - 1) / tile_size) {}

void TileGrid::pixels(size_t t, int& x0, int& y0, int& x1, int& y1) const {
    x0 = static_cast<int>(t % static_cast<size_t>(nx)) * size;
    y0 = static_cast<int>(t / static_cast<size_t>(nx)) * size;
    x1 = std::min(width, x0 + size) - 1;
    y1 = std::min(height, y0 + size) - 1;
}

TileBins bin_items(const std::vector<PassItem>& items, const TileGrid& grid) {
    TileBins bins;
    const size_t ntiles = grid.count();
    const int ts = grid.size;
    bins.start.assign(ntiles + 1, 0);
    for (const PassItem& it : items) {
        if (!it.on_screen()) continue;
        for (int ty = it.y0 / ts; ty <= it.y1 / ts; ++ty) {
            for (int tx = it.x0 / ts; tx <= it.x1 / ts; ++tx) ++bins.start[ty * grid.nx + tx + 1];
        }
    }
    for (size_t t = 0; t < ntiles; ++t) bins.start[t + 1] += bins.start[t];
    bins.items.resize(bins.start[ntiles]);
    std::vector<uint64_t> fill(bins.start.begin(), bins.start.end() - 1);
    for (size_t k = 0; k < items.size(); ++k) {
        const PassItem& it = items[k];
        if (!it.on_screen()) continue;
        for (int ty = it.y0 / ts; ty <= it.y1 / ts; ++ty) {
            for (int tx = it.x0 / ts; tx <= it.x1 / ts; ++tx) {
                bins.items[fill[ty * grid.nx + tx]++] = static_cast<uint32_t>(k);
            }
        }
    }
    return bins;
}

}  // namespace amrstitch
