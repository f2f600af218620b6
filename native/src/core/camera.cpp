#include "core/camera.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace amrstitch {
namespace {

// M_PI is POSIX, not C++17: MSVC and MinGW lack it without _USE_MATH_DEFINES.
constexpr double kPi = 3.14159265358979323846;

Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
// v / |v|, scaled first by its largest component so that neither huge nor tiny
// coordinates overflow or underflow the squares; `what` says why a zero vector is bad.
Vec3 normalized(const Vec3& v, const char* what) {
    for (double x : v) {
        if (!std::isfinite(x)) {
            throw std::invalid_argument(
                "camera: a direction is not finite: eye, target and up must be finite and "
                "their differences must not overflow");
        }
    }
    const double m = std::max({std::fabs(v[0]), std::fabs(v[1]), std::fabs(v[2])});
    if (!(m > 0)) throw std::invalid_argument(std::string("camera: ") + what);
    const Vec3 s{v[0] / m, v[1] / m, v[2] / m};
    const double n = std::sqrt(dot(s, s));
    return {s[0] / n, s[1] / n, s[2] / n};
}

void check_finite(const Vec3& v, const char* name) {
    for (double x : v) {
        if (!std::isfinite(x)) {
            throw std::invalid_argument(std::string("camera: ") + name + " must be finite");
        }
    }
}

void check_size(int width, int height) {
    if (width < 1 || height < 1 || width > 65536 || height > 65536) {
        throw std::invalid_argument("camera: width and height must be in 1..65536");
    }
    // The float32 RGBA image of a pass: 2^28 pixels are 4 GiB.
    if (static_cast<int64_t>(width) * height > kMaxPixels) {
        throw std::invalid_argument("camera: " + std::to_string(width) + " x " +
                                    std::to_string(height) +
                                    " pixels is more than the 2^28 (16384 x 16384) a render "
                                    "supports (4 GiB per pass image)");
    }
}

// Rotation part of look_at; fills both directions exactly (no numerical inverse).
void look_at_frame(const Vec3& eye, const Vec3& target, const Vec3& up, Mat4& w2c, Mat4& c2w) {
    check_finite(eye, "eye");
    check_finite(target, "target");
    check_finite(up, "up");
    const Vec3 f = normalized(sub(target, eye), "target equals eye");
    const Vec3 r =
        normalized(cross(f, normalized(up, "up is zero")), "up is parallel to the view direction");
    const Vec3 u = cross(r, f);
    w2c = {{{r[0], r[1], r[2], -dot(r, eye)},
            {u[0], u[1], u[2], -dot(u, eye)},
            {-f[0], -f[1], -f[2], dot(f, eye)},
            {0, 0, 0, 1}}};
    c2w = {{{r[0], u[0], -f[0], eye[0]},
            {r[1], u[1], -f[1], eye[1]},
            {r[2], u[2], -f[2], eye[2]},
            {0, 0, 0, 1}}};
}

}  // namespace

Mat4 inverse(const Mat4& m) {
    // Gauss-Jordan with partial pivoting on [m | I].
    double a[4][8];
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) {
            a[i][j] = m[i][j];
            a[i][j + 4] = i == j ? 1.0 : 0.0;
        }
    }
    for (int c = 0; c < 4; ++c) {
        int p = c;
        for (int i = c + 1; i < 4; ++i) {
            if (std::fabs(a[i][c]) > std::fabs(a[p][c])) p = i;
        }
        if (!(std::fabs(a[p][c]) > 0) || !std::isfinite(a[p][c])) {
            throw std::invalid_argument("camera: matrix is singular");
        }
        if (p != c) {
            for (int j = 0; j < 8; ++j) std::swap(a[p][j], a[c][j]);
        }
        const double inv = 1.0 / a[c][c];
        for (int j = 0; j < 8; ++j) a[c][j] *= inv;
        for (int i = 0; i < 4; ++i) {
            if (i == c || a[i][c] == 0.0) continue;
            const double f = a[i][c];
            for (int j = 0; j < 8; ++j) a[i][j] -= f * a[c][j];
        }
    }
    Mat4 out{};
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) out[i][j] = a[i][j + 4];
    }
    return out;
}

Camera Camera::look_at(const Vec3& eye, const Vec3& target, const Vec3& up, double fov_y_deg,
                       int width, int height) {
    check_size(width, height);
    if (!(fov_y_deg > 0 && fov_y_deg < 180)) {
        throw std::invalid_argument("camera: fov_y_deg must be in (0, 180)");
    }
    Camera c;
    c.width_ = width;
    c.height_ = height;
    look_at_frame(eye, target, up, c.w2c_, c.c2w_);
    const double t = std::tan(fov_y_deg * kPi / 360.0);
    const double aspect = static_cast<double>(width) / height;
    // The matrix's own near/far (1, 2) only matter for depth; rays are not clipped.
    const double n = 1.0, f = 2.0;
    c.proj_ = {{{1.0 / (aspect * t), 0, 0, 0},
                {0, 1.0 / t, 0, 0},
                {0, 0, -(f + n) / (f - n), -2 * f * n / (f - n)},
                {0, 0, -1, 0}}};
    c.near_ = 0.0;
    c.far_ = std::numeric_limits<double>::infinity();
    return c;
}

Camera Camera::orthographic(const Vec3& eye, const Vec3& target, const Vec3& up,
                            double ortho_height, int width, int height) {
    check_size(width, height);
    if (!(ortho_height > 0) || !std::isfinite(ortho_height)) {
        throw std::invalid_argument("camera: ortho_height must be positive");
    }
    Camera c;
    c.width_ = width;
    c.height_ = height;
    c.ortho_ = true;
    look_at_frame(eye, target, up, c.w2c_, c.c2w_);
    const double aspect = static_cast<double>(width) / height;
    const double n = 1.0, f = 2.0;
    c.proj_ = {{{2.0 / (ortho_height * aspect), 0, 0, 0},
                {0, 2.0 / ortho_height, 0, 0},
                {0, 0, -2.0 / (f - n), -(f + n) / (f - n)},
                {0, 0, 0, 1}}};
    // Everything in front of the eye plane is seen.
    c.near_ = 0.0;
    c.far_ = std::numeric_limits<double>::infinity();
    return c;
}

Camera Camera::from_matrices(const Mat4& world_to_camera, const Mat4& projection, int width,
                             int height) {
    check_size(width, height);
    for (const auto& row : world_to_camera) {
        for (double v : row) {
            if (!std::isfinite(v)) {
                throw std::invalid_argument("camera: world_to_camera has non-finite entries");
            }
        }
    }
    for (const auto& row : projection) {
        for (double v : row) {
            if (!std::isfinite(v)) {
                throw std::invalid_argument("camera: projection has non-finite entries");
            }
        }
    }
    Camera c;
    c.width_ = width;
    c.height_ = height;
    c.w2c_ = world_to_camera;
    c.proj_ = projection;
    c.c2w_ = inverse(world_to_camera);
    const Mat4& p = projection;
    c.ortho_ = p[3][3] != 0.0;
    if (p[0][0] == 0.0 || p[1][1] == 0.0) throw std::invalid_argument("camera: bad projection");
    if (c.ortho_) {
        // z_ndc = p22 * z + p23 with z = -near -> -1, z = -far -> +1.
        c.near_ = (p[2][3] + 1.0) / p[2][2];
        c.far_ = (p[2][3] - 1.0) / p[2][2];
    } else {
        // p22 = -(f+n)/(f-n), p23 = -2fn/(f-n).
        c.near_ = p[2][3] / (p[2][2] - 1.0);
        c.far_ =
            p[2][2] == -1.0 ? std::numeric_limits<double>::infinity() : p[2][3] / (p[2][2] + 1.0);
    }
    if (!(c.near_ < c.far_)) throw std::invalid_argument("camera: near plane beyond far plane");
    if (!c.ortho_ && c.near_ < 0) c.near_ = 0;
    return c;
}

Camera Camera::in_frame(const Vec3& origin, double scale, double cell, const Vec3& centre) const {
    Camera c = *this;
    // Camera space is scaled with the world (a similarity), so the rotation part of both
    // matrices stays and only translations, clip distances and the orthographic size scale.
    double magnitude = 0;
    for (int i = 0; i < 3; ++i) {
        magnitude = std::max(
            {magnitude, std::fabs(origin[i]), std::fabs(c2w_[i][3]), std::fabs(w2c_[i][3])});
        double t = w2c_[i][3];
        for (int j = 0; j < 3; ++j) t += w2c_[i][j] * origin[j];
        c.w2c_[i][3] = t / scale;
        c.c2w_[i][3] = (c2w_[i][3] - origin[i]) / scale;
    }
    c.near_ = near_ / scale;
    c.far_ = far_ / scale;
    if (ortho_) {
        c.proj_[0][0] = proj_[0][0] * scale;
        c.proj_[1][1] = proj_[1][1] * scale;
    }
    // Rounding of the world coordinates (eye, origin) and of the view direction over the
    // distance to the data, in frame units.
    const Vec3 eye{c.c2w_[0][3], c.c2w_[1][3], c.c2w_[2][3]};
    const double dist = std::sqrt(dot(sub(eye, centre), sub(eye, centre)));
    const double error = 2.220446049250313e-16 * (magnitude / scale + dist);
    if (!(error <= 1e-3 * cell)) {
        std::ostringstream m;
        m.precision(3);
        m << "camera: its world coordinates (up to " << magnitude
          << ") are too large for the data's finest cells (" << cell * scale
          << " world units): in double precision its rays are placed only to " << error / cell
          << " of a finest cell (the limit is 1e-3); move the data and the camera closer to "
             "the world origin";
        throw std::invalid_argument(m.str());
    }
    return c;
}

Ray Camera::ray(int px, int py) const {
    const double x = (px + 0.5) / width_ * 2.0 - 1.0;
    const double y = 1.0 - (py + 0.5) / height_ * 2.0;
    const Mat4& m = c2w_;
    Ray r;
    Vec3 dc;
    if (ortho_) {
        const Vec3 pc{(x - proj_[0][3]) / proj_[0][0], (y - proj_[1][3]) / proj_[1][1], 0.0};
        for (int i = 0; i < 3; ++i) {
            r.o[i] = m[i][0] * pc[0] + m[i][1] * pc[1] + m[i][3];
        }
        dc = {0.0, 0.0, -1.0};
    } else {
        r.o = {m[0][3], m[1][3], m[2][3]};
        dc = {(x + proj_[0][2]) / proj_[0][0], (y + proj_[1][2]) / proj_[1][1], -1.0};
    }
    Vec3 dw;
    for (int i = 0; i < 3; ++i) dw[i] = m[i][0] * dc[0] + m[i][1] * dc[1] + m[i][2] * dc[2];
    const double len = std::sqrt(dot(dw, dw));
    r.d = dw;
    r.tmin = near_ * len;
    r.tmax = std::isinf(far_) ? far_ : far_ * len;
    finish_ray(r);
    return r;
}

std::array<double, 3> Camera::project(const Vec3& p) const {
    double pc[4];
    for (int i = 0; i < 4; ++i) {
        pc[i] = w2c_[i][0] * p[0] + w2c_[i][1] * p[1] + w2c_[i][2] * p[2] + w2c_[i][3];
    }
    const double depth = -pc[2];
    double clip[4];
    for (int i = 0; i < 4; ++i) {
        clip[i] =
            proj_[i][0] * pc[0] + proj_[i][1] * pc[1] + proj_[i][2] * pc[2] + proj_[i][3] * pc[3];
    }
    if (!ortho_ && !(depth > 0)) {
        const double nan = std::numeric_limits<double>::quiet_NaN();
        return {nan, nan, depth};
    }
    const double w = ortho_ ? 1.0 : clip[3];
    return {(clip[0] / w + 1.0) * 0.5 * width_, (1.0 - clip[1] / w) * 0.5 * height_, depth};
}

bool Camera::pixel_bounds(const Vec3* pts, int n, int& x0, int& y0, int& x1, int& y1) const {
    double lo_x = INFINITY, lo_y = INFINITY, hi_x = -INFINITY, hi_y = -INFINITY;
    double dmin = INFINITY, dmax = -INFINITY;
    for (int i = 0; i < n; ++i) {
        const auto q = project(pts[i]);
        dmin = std::min(dmin, q[2]);
        dmax = std::max(dmax, q[2]);
        lo_x = std::min(lo_x, q[0]);
        hi_x = std::max(hi_x, q[0]);
        lo_y = std::min(lo_y, q[1]);
        hi_y = std::max(hi_y, q[1]);
    }
    // Depth is in camera units; rays see depths in [near, far].
    if (dmax <= near_ || dmin >= far_) return false;
    if (!ortho_ && dmin <= 0) {
        // Straddles the eye plane: its projection is unbounded.
        lo_x = lo_y = -INFINITY;
        hi_x = hi_y = INFINITY;
    }
    if (std::isnan(lo_x) || std::isnan(hi_x) || std::isnan(lo_y) || std::isnan(hi_y)) {
        lo_x = lo_y = -INFINITY;
        hi_x = hi_y = INFINITY;
    }
    // Pixels whose centre px + 0.5 lies in [lo, hi] widened by kBoundsMargin: a cell
    // lies in the convex hull of its corners, so no other ray can meet it. The margin
    // covers the rounding of projection against ray generation (far below it in the
    // mesh frame); it must stay small, since most stitch cells are below a pixel and a
    // wider rectangle makes every one of them tested against pixels it cannot cover.
    auto margin = [](double v) {
        return std::isfinite(v) ? kBoundsMargin * (1.0 + std::fabs(v)) : 0.0;
    };
    auto lo_pix = [&](double v, int size) {
        const double f = std::ceil(v - 0.5 - margin(v));
        return f < 0 ? 0 : (f > size ? size : static_cast<int>(f));
    };
    auto hi_pix = [&](double v, int size) {
        const double f = std::floor(v - 0.5 + margin(v));
        return f < -1 ? -1 : (f > size - 1 ? size - 1 : static_cast<int>(f));
    };
    x0 = lo_pix(lo_x, width_);
    y0 = lo_pix(lo_y, height_);
    x1 = hi_pix(hi_x, width_);
    y1 = hi_pix(hi_y, height_);
    return x0 <= x1 && y0 <= y1;
}

Camera camera_in_mesh_frame(const Camera& camera, const Hierarchy& h, int finest_level) {
    const Vec3& dx = h.level(finest_level).dx;
    const IndexBox& d = h.level(0).domain;
    Vec3 centre;
    for (int a = 0; a < 3; ++a) {
        centre[a] = h.origin()[a] +
                    0.5 * (static_cast<double>(d.lo[a]) + static_cast<double>(d.hi[a]) + 1.0) *
                        h.level(0).dx[a];
    }
    return camera.in_frame(h.world_corner(), h.frame_scale(), std::min({dx[0], dx[1], dx[2]}),
                           centre);
}

}  // namespace amrstitch
