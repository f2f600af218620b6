#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "bindings/bindings.h"
#include "core/camera.h"

namespace py = pybind11;

namespace amrstitch::bindings {
namespace {

Vec3 vec3(const std::vector<double>& v, const char* what) {
    if (v.size() != 3) throw py::value_error(std::string(what) + " must have three values");
    return {v[0], v[1], v[2]};
}

Mat4 mat4(const py::object& obj, const char* what) {
    // Accepts numpy arrays, nested sequences and Blender's mathutils.Matrix (a sequence).
    py::module_ np = py::module_::import("numpy");
    auto a = py::array_t < double,
         py::array::c_style | py::array::forcecast > ::ensure(np.attr("asarray")(obj, "float64"));
    if (!a || a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4) {
        throw py::value_error(std::string(what) + " must be a 4x4 matrix");
    }
    Mat4 m;
    auto r = a.unchecked<2>();
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) m[i][j] = r(i, j);
    }
    return m;
}

py::array to_array(const Mat4& m) {
    py::array_t<double> out({4, 4});
    auto w = out.mutable_unchecked<2>();
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) w(i, j) = m[i][j];
    }
    return out;
}

}  // namespace

void bind_camera(py::module_& m) {
    py::class_<Camera>(m, "Camera", R"doc(
A perspective or orthographic camera. Row 0 of the image is at the top; pixel (px, py)
has its centre at (px + 0.5, py + 0.5). Rays are origin + t * direction with a unit
direction, so t is world distance. look_at / orthographic cameras see everything in
front of the eye (plane); from_matrices cameras clip to the projection's near/far planes.
)doc")
        .def_static(
            "look_at",
            [](const std::vector<double>& eye, const std::vector<double>& target,
               const std::vector<double>& up, double fov_y_deg, int width, int height) {
                return Camera::look_at(vec3(eye, "eye"), vec3(target, "target"), vec3(up, "up"),
                                       fov_y_deg, width, height);
            },
            py::arg("eye"), py::arg("target"), py::arg("up"), py::arg("fov_y_deg"),
            py::arg("width"), py::arg("height"),
            "Perspective camera; fov_y_deg is the full vertical angle.")
        .def_static(
            "orthographic",
            [](const std::vector<double>& eye, const std::vector<double>& target,
               const std::vector<double>& up, double ortho_height, int width, int height) {
                return Camera::orthographic(vec3(eye, "eye"), vec3(target, "target"),
                                            vec3(up, "up"), ortho_height, width, height);
            },
            py::arg("eye"), py::arg("target"), py::arg("up"), py::arg("ortho_height"),
            py::arg("width"), py::arg("height"),
            "Orthographic camera showing ortho_height world units vertically.")
        .def_static(
            "from_matrices",
            [](const py::object& w2c, const py::object& proj, int width, int height) {
                return Camera::from_matrices(mat4(w2c, "world_to_camera"), mat4(proj, "projection"),
                                             width, height);
            },
            py::arg("world_to_camera"), py::arg("projection"), py::arg("width"), py::arg("height"),
            "From a 4x4 world-to-camera matrix (camera looks along -z) and a 4x4 OpenGL "
            "projection (e.g. Blender's camera.calc_matrix_camera); clips to its near/far.")
        .def_property_readonly("width", &Camera::width)
        .def_property_readonly("height", &Camera::height)
        .def_property_readonly("is_orthographic", &Camera::is_orthographic)
        .def_property_readonly("world_to_camera",
                               [](const Camera& c) { return to_array(c.world_to_camera()); })
        .def_property_readonly("projection",
                               [](const Camera& c) { return to_array(c.projection()); })
        .def_property_readonly("near", &Camera::clip_near)
        .def_property_readonly("far", &Camera::clip_far)
        .def(
            "project",
            [](const Camera& c,
               py::array_t<double, py::array::c_style | py::array::forcecast> pts) {
                if (pts.ndim() == 1 && pts.shape(0) == 3) pts = pts.reshape({1, 3});
                if (pts.ndim() != 2 || pts.shape(1) != 3) {
                    throw py::value_error("points must have shape (N, 3)");
                }
                const py::ssize_t n = pts.shape(0);
                py::array_t<double> out({n, py::ssize_t(2)});
                auto r = pts.unchecked<2>();
                auto w = out.mutable_unchecked<2>();
                for (py::ssize_t i = 0; i < n; ++i) {
                    const auto q = c.project({r(i, 0), r(i, 1), r(i, 2)});
                    w(i, 0) = q[0];
                    w(i, 1) = q[1];
                }
                return out;
            },
            py::arg("points"),
            "(N, 2) pixel coordinates (x right, y down; pixel centres at half-integers) of "
            "(N, 3) world points; NaN for points behind a perspective camera.")
        .def(
            "ray",
            [](const Camera& c, int px, int py) {
                if (px < 0 || py < 0 || px >= c.width() || py >= c.height()) {
                    throw py::index_error("pixel out of range");
                }
                const Ray r = c.ray(px, py);
                return py::make_tuple(py::make_tuple(r.o[0], r.o[1], r.o[2]),
                                      py::make_tuple(r.d[0], r.d[1], r.d[2]), r.tmin, r.tmax);
            },
            py::arg("px"), py::arg("py"),
            "(origin, direction, tmin, tmax) of the ray through the centre of pixel (px, py).")
        .def(
            "rays",
            [](const Camera& c) {
                const py::ssize_t h = c.height(), w = c.width();
                py::array_t<double> origins({h, w, py::ssize_t(3)});
                py::array_t<double> directions({h, w, py::ssize_t(3)});
                double* o = origins.mutable_data();
                double* d = directions.mutable_data();
                {
                    py::gil_scoped_release release;
                    for (py::ssize_t y = 0; y < h; ++y) {
                        for (py::ssize_t x = 0; x < w; ++x) {
                            const Ray r = c.ray(static_cast<int>(x), static_cast<int>(y));
                            const py::ssize_t i = 3 * (y * w + x);
                            for (int k = 0; k < 3; ++k) {
                                o[i + k] = r.o[k];
                                d[i + k] = r.d[k];
                            }
                        }
                    }
                }
                return py::make_tuple(origins, directions);
            },
            "(origins, directions): (H, W, 3) arrays of every pixel's ray (unit directions), "
            "row 0 at the top; t along them is what render(depth=...) takes.")
        .def("__repr__", [](const Camera& c) {
            return std::string("<amrstitch.Camera ") +
                   (c.is_orthographic() ? "orthographic " : "perspective ") +
                   std::to_string(c.width()) + "x" + std::to_string(c.height()) + ">";
        });
}

}  // namespace amrstitch::bindings
