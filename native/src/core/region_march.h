// Marching a ray through a box of axis-aligned lattice cubes with a 3D DDA: a regular
// region (its values are the box's data) or a dual block (its gathered corner values).
// Inside such a cube the cube parameters are linear in position, so every sample's
// trilinear value is exact.
#pragma once

#include <cstdint>
#include <vector>

#include "core/dual_blocks.h"
#include "core/integrate.h"
#include "core/mesh.h"

namespace amrstitch {

struct RegionMarch {
    // Corner values, x fastest: a region's box data in the hierarchy's storage (one of the
    // two is set), or a block's gathered values (data).
    const double* data;
    const float* data32;
    const uint64_t* clear;  // one bit per cube (x fastest): transparent, skip it
    // One bit per group of kGroup^3 cubes (x fastest, groups aligned to clo): every cube
    // of the group is transparent, so a ray crosses it in one step (null: none).
    const uint64_t* group_clear;
    Index3 gstride;     // group strides: 1, groups in x, groups in x * y
    Index3 blo;         // index of data[0]
    Index3 stride;      // 1, nx, nx * ny
    Index3 clo, chi;    // cube index range
    Index3 cstride;     // cube strides: 1, cubes in x, cubes in x * y
    Vec3 org, dx, inv;  // hierarchy origin, the level's dx and 1 / dx
    // Lattice plane coordinate: the same expression as Hierarchy::cell_centre, so the
    // value is bit-identical to every other code path's (rule 1 in ray_cell.h).
    double coord(int k, int64_t i) const { return org[k] + (static_cast<double>(i) + 0.5) * dx[k]; }
};

RegionMarch region_march(const Hierarchy& h, const RegularRegion& r);
RegionMarch block_march(const Hierarchy& h, const DualBlocks& blocks, const DualBlock& b);

// Transparent runs are skipped a group of kGroup^3 cubes at a time.
constexpr int kGroupShift = 2;
constexpr int64_t kGroup = int64_t{1} << kGroupShift;

// Which cubes are transparent under sh (Shading::skip), one bit each: decided once per
// cube per pass instead of once per ray crossing. The cubes' bits come first, then one bit
// per group (RegionMarch::group_clear), transparency_words(cubes) words in all.
void transparent_cubes(const RegionMarch& R, const Shading& sh, std::vector<uint64_t>& bits);
size_t transparency_words(const IndexBox& cubes);
// Points R's clear and group_clear into bits (as transparent_cubes wrote them).
void attach_transparency(RegionMarch& R, const std::vector<uint64_t>& bits);
// Are the first n bits all set?
bool all_set(const std::vector<uint64_t>& bits, int64_t n);

// Ray-cell crossings: all of them, and those that were not transparent.
struct Crossings {
    uint64_t all = 0, shaded = 0;
};

// Integrates [a, b] (inside the cubes) cube by cube into acc, counting crossings; only
// the part inside the ray's range [cut0, cut1] contributes (integrate_box).
void march_region(const Ray& ray, double a, double b, const RegionMarch& R, const Shading& sh,
                  Accum& acc, Crossings& count);

}  // namespace amrstitch
