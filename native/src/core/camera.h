// Pinhole (perspective) and orthographic cameras, built either from look-at parameters
// or from the two matrices Blender gives (world_to_camera and an OpenGL projection).
//
// Conventions: camera looks along its -z axis, y up. Pixel (px, py) has row 0 at the
// top and its centre at (px + 0.5, py + 0.5); NDC x = (px+0.5)/W*2-1, y = 1-(py+0.5)/H*2.
// A ray is origin + t * dir with |dir| = 1, so t is world distance; [tmin, tmax] is the
// part between the clip planes (look_at cameras: from the eye / eye plane to infinity).
#pragma once

#include <array>
#include <cstdint>

#include "core/index_box.h"
#include "core/ray_cell.h"

namespace amrstitch {

// Most pixels a camera may have (width and height each at most 65536).
constexpr int64_t kMaxPixels = int64_t(1) << 28;
// Margin of pixel_bounds, relative to the projected coordinate (plus as much in pixels):
// far above the rounding of a projection (about 1e-16 relative), far below a pixel.
constexpr double kBoundsMargin = 1e-6;

using Mat4 = std::array<std::array<double, 4>, 4>;  // row-major, acts on column vectors

Mat4 inverse(const Mat4& m);  // throws std::invalid_argument when singular

class Camera {
  public:
    static Camera look_at(const Vec3& eye, const Vec3& target, const Vec3& up, double fov_y_deg,
                          int width, int height);
    static Camera orthographic(const Vec3& eye, const Vec3& target, const Vec3& up,
                               double ortho_height, int width, int height);
    // projection in OpenGL convention (as Blender's calc_matrix_camera returns); its near
    // and far planes clip the rays.
    static Camera from_matrices(const Mat4& world_to_camera, const Mat4& projection, int width,
                                int height);

    int width() const { return width_; }
    int height() const { return height_; }
    bool is_orthographic() const { return ortho_; }
    const Mat4& world_to_camera() const { return w2c_; }
    const Mat4& projection() const { return proj_; }
    // Clip distances along the camera's -z axis, in camera units (far may be inf).
    double clip_near() const { return near_; }
    double clip_far() const { return far_; }

    // The same camera in a frame where world = origin + scale * frame (Hierarchy's mesh
    // frame): rays, projections and clip distances all in frame units, t included.
    // Throws std::invalid_argument when the camera's world coordinates are too large for
    // its rays to be placed to 1e-3 of `cell` (frame units) near `centre` (frame).
    Camera in_frame(const Vec3& origin, double scale, double cell, const Vec3& centre) const;

    // The ray through the centre of pixel (px, py).
    Ray ray(int px, int py) const;
    // Pixel coordinates (x right, y down, pixel centres at half-integers) and camera-space
    // depth (-z, positive in front). For depth <= 0 (perspective) x and y are NaN.
    std::array<double, 3> project(const Vec3& p) const;
    // Conservative inclusive pixel range whose centres may see the convex hull of pts:
    // the centres inside its projection, widened by kBoundsMargin relative to the
    // coordinate (camera.cpp).
    // Returns false when nothing can be visible (all points behind the eye).
    bool pixel_bounds(const Vec3* pts, int n, int& x0, int& y0, int& x1, int& y1) const;

  private:
    void finish();  // derives camera-to-world and the clip distances

    int width_ = 1, height_ = 1;
    bool ortho_ = false;
    Mat4 w2c_{}, proj_{}, c2w_{};
    double near_ = 0.0, far_ = 0.0;
};

// `camera` converted into the mesh frame of `h` (Hierarchy's comment), checked against
// the cells of `finest_level` (Camera::in_frame). The renderer works with this one.
Camera camera_in_mesh_frame(const Camera& camera, const Hierarchy& h, int finest_level);

}  // namespace amrstitch
