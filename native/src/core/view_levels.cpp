#include "core/view_levels.h"

#include <algorithm>
#include <cmath>

namespace amrstitch {
namespace {

// Longest on-screen length of the three edges of a cell of size dx at corner p, or inf
// where the corner is not in front of a perspective camera.
double edge_pixels(const Camera& camera, const Vec3& p, const Vec3& dx) {
    const auto q = camera.project(p);
    if (!camera.is_orthographic() && !(q[2] > 0)) return INFINITY;
    double longest = 0;
    for (int k = 0; k < 3; ++k) {
        Vec3 e = p;
        e[k] += dx[k];
        const auto r = camera.project(e);
        if (!camera.is_orthographic() && !(r[2] > 0)) return INFINITY;
        longest = std::max(longest, std::hypot(r[0] - q[0], r[1] - q[1]));
    }
    return longest;
}

}  // namespace

std::vector<double> level_cell_pixels(const Hierarchy& h, const Camera& camera, int max_level) {
    const int top = std::min(max_level, h.num_levels() - 1);
    std::vector<double> out(static_cast<size_t>(std::max(top + 1, 0)), 0.0);
    const Vec3& org = h.origin();
    for (int l = 0; l <= top; ++l) {
        const Level& lev = h.level(l);
        double best = 0;
        for (const IndexBox& b : lev.boxes) {
            // The box's outer cell faces.
            Vec3 lo, hi, corner[8];
            for (int k = 0; k < 3; ++k) {
                lo[k] = org[k] + static_cast<double>(b.lo[k]) * lev.dx[k];
                hi[k] = org[k] + static_cast<double>(b.hi[k] + 1) * lev.dx[k];
            }
            box_corners(lo, hi, corner);
            int x0, y0, x1, y1;
            if (!camera.pixel_bounds(corner, 8, x0, y0, x1, y1)) continue;
            // The corner nearest the camera (smallest depth) shows the largest cells.
            int near = 0;
            double dmin = INFINITY;
            for (int c = 0; c < 8; ++c) {
                const double d = camera.project(corner[c])[2];
                if (d < dmin) {
                    dmin = d;
                    near = c;
                }
            }
            if (!camera.is_orthographic() && !(dmin > camera.clip_near())) {
                best = INFINITY;  // the box reaches the eye plane: its cells grow without bound
                break;
            }
            best = std::max(best, edge_pixels(camera, corner[near], lev.dx));
        }
        out[static_cast<size_t>(l)] = best;
    }
    return out;
}

int finest_level_for_view(const std::vector<double>& cell_pixels, double min_pixels) {
    const int n = static_cast<int>(cell_pixels.size());
    if (n == 0) return 0;
    if (!(min_pixels > 0)) return n - 1;
    int l = 0;
    while (l + 1 < n && cell_pixels[static_cast<size_t>(l + 1)] >= min_pixels) ++l;
    return l;
}

}  // namespace amrstitch
