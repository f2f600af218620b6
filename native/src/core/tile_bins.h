// Tile binning: the image is cut into square tiles, and each on-screen pass item is
// listed in every tile its pixel bounds touch (compressed rows: one list per tile).
#pragma once

#include <cstdint>
#include <vector>

#include "core/pass_plan.h"

namespace amrstitch {

struct TileGrid {
    int width = 0, height = 0, size = 32;  // image and tile side, in pixels
    int nx = 0, ny = 0;                    // tiles per row and column
    TileGrid(int w, int h, int tile_size);
    size_t count() const { return static_cast<size_t>(nx) * ny; }
    // Inclusive pixel range of tile t.
    void pixels(size_t t, int& x0, int& y0, int& x1, int& y1) const;
};

struct TileBins {
    std::vector<uint64_t> start;  // tile t's items are items[start[t] .. start[t + 1])
    std::vector<uint32_t> items;  // indices into the pass's items
    uint64_t bytes() const {
        return items.size() * sizeof(uint32_t) + start.size() * sizeof(uint64_t);
    }
};

TileBins bin_items(const std::vector<PassItem>& items, const TileGrid& grid);

}  // namespace amrstitch
