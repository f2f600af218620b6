// Per-view level choice: how large each level's cells appear in a view, and the finest
// level worth rendering when levels whose cells all appear smaller than a given number of
// pixels are left out ("model only what the scene requires"; its error is measured in
// bench/bench_level_choice.py).
#pragma once

#include <vector>

#include "core/camera.h"
#include "core/hierarchy.h"

namespace amrstitch {

// Per level 0..max_level: the largest on-screen length, in pixels, of a cell edge at the
// corner of one of the level's boxes nearest the camera, over the boxes that may be
// visible (Camera::pixel_bounds); 0 where none is, inf where a visible box reaches the
// eye plane of a perspective camera. camera and h in the same frame.
std::vector<double> level_cell_pixels(const Hierarchy& h, const Camera& camera, int max_level);

// The finest level l such that levels 1..l all have cell_pixels >= min_pixels (0 when
// level 1 has not): the levels kept. min_pixels <= 0 keeps them all.
int finest_level_for_view(const std::vector<double>& cell_pixels, double min_pixels);

}  // namespace amrstitch
