// Everything a render is configured with, passed from Python to C++ as one object.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/index_box.h"
#include "core/integrate.h"
#include "core/transfer_function.h"

namespace amrstitch {

enum class PassOrder : uint8_t { TopDown = 0, BottomUp = 1 };

// How a ray meets the faces of general (stitch and border) cells: the bilinear patches
// the trilinear interpolant has (exact, the default), or each face split into two
// triangles (the first renderer's approximation; 4-14 % faster in bench_faces.txt, and
// off by the slivers in between, gaps and overhangs at the mesh's outer boundary).
enum class Faces : uint8_t { Triangles = 0, Exact = 1 };

// Limits on each camera ray beyond the camera's own clip planes (depth compositing,
// bricks). A cell crossing that straddles a limit keeps its samples where the whole
// crossing puts them; only the slabs are shortened (integrate.h), so complementary
// ranges composite to the unlimited result.
struct RayRange {
    // Per pixel (row 0 on top, x fastest), t along the camera ray; empty: no limit.
    std::vector<double> near, far;
    // An axis-aligned world box; a ray keeps only its part inside (half-open like the
    // lattice planes of ray_cell.h rule 1, so adjacent boxes share no ray piece).
    bool has_box = false;
    Vec3 box_lo{0, 0, 0}, box_hi{0, 0, 0};

    bool any() const { return has_box || !near.empty() || !far.empty(); }
};

// How a cell crossing is integrated: samples_per_cell midpoint Riemann-sum samples (the
// paper, the default), or samples_per_cell pre-integrated pieces (preintegration.h).
enum class Integration : uint8_t { Samples = 0, Preintegrated = 1 };

struct RenderSettings {
    std::vector<LevelStyle> levels;  // per level; missing levels use weights 1
    PassOrder order = PassOrder::TopDown;
    int samples_per_cell = 2;
    Mapping mapping = Mapping::Linear;
    Faces faces = Faces::Exact;
    Integration integration = Integration::Samples;
    int threads = 0;                               // 0: all hardware threads
    int tile_size = 32;                            // pixels per tile side
    std::array<double, 4> background{0, 0, 0, 0};  // premultiplied RGBA behind the volume
    int debug_x = -1, debug_y = -1;  // copy this pixel's sorted segments into the result
    // Project every cell, transparent ones too, and check per pixel that the segments
    // chain (unchained_pixels). Off: cells and regions that are transparent under the
    // transfer function are culled and segments that carry nothing are dropped; merging
    // them is the identity (T = 1, E = 0), so the image is bit for bit the same.
    bool check_watertight = false;
    RayRange range;
    // Keep the image in double (PassResult::image64) instead of float: for compositing
    // several renders (bricks, depth layers) without float rounding in between.
    bool double_image = false;
    // Progressive reuse (pass_reuse.h): memory the segments kept from one pass for the
    // next may take; tiles beyond it are rendered from scratch. 0: every pass from scratch.
    size_t reuse_bytes = size_t{512} << 20;
    // Levels rendered (view_levels.h): at most 0..max_level (-1: all), and without the
    // levels whose cells all appear smaller than min_cell_pixels in this view (0: keep
    // them). The image is then that of the mesh of the kept levels, exactly.
    int max_level = -1;
    double min_cell_pixels = 0.0;
};

// The shading of one level's cells under these settings.
inline Shading shading_for(const TransferFunction& tf, const RenderSettings& s, int level) {
    Shading sh;
    sh.tf = &tf;
    sh.samples = s.samples_per_cell;
    sh.mapping = s.mapping;
    sh.inv_unit = 1.0 / tf.unit();
    const size_t l = static_cast<size_t>(level);
    sh.style = l < s.levels.size() ? s.levels[l] : LevelStyle{};
    sh.plain_style = sh.style.opacity == 1.0 && sh.style.saturation == 1.0;
    return sh;
}

}  // namespace amrstitch
