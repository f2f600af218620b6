#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <thread>
#include <vector>

#include "bindings/bindings.h"
#include "core/mesh.h"

namespace py = pybind11;

namespace amrstitch::bindings {
namespace {

// Runs fn(i) for i in [0, n) on all cores; fn must be thread-safe.
template <typename Fn>
void parallel_points(size_t n, Fn fn) {
    const size_t threads =
        std::max<size_t>(1, std::min<size_t>(std::thread::hardware_concurrency(), n / 256 + 1));
    std::vector<std::thread> pool;
    for (size_t t = 0; t < threads; ++t) {
        pool.emplace_back([=, &fn] {
            for (size_t i = t * n / threads; i < (t + 1) * n / threads; ++i) fn(i);
        });
    }
    for (auto& th : pool) th.join();
}

py::array_t<double, py::array::c_style | py::array::forcecast> points_array(
    const py::array_t<double, py::array::c_style | py::array::forcecast>& pts) {
    if (pts.ndim() != 2 || pts.shape(1) != 3) throw py::value_error("points must be (N, 3)");
    return pts;
}

}  // namespace

void bind_mesh(py::module_& m) {
    py::class_<Mesh, std::shared_ptr<Mesh>>(m, "Mesh", R"doc(
Dual cells and stitch cells of a hierarchy (DESIGN.md section 4).

Regular dual cells are kept implicit per box; stitch and border cells are stored as
eight vertex references. The interpolant is continuous across every level boundary.
)doc")
        .def(py::init([](std::shared_ptr<Hierarchy> h, py::object max_level) {
                 const int ml = max_level.is_none() ? -1 : max_level.cast<int>();
                 py::gil_scoped_release release;
                 return std::make_shared<Mesh>(h, ml);
             }),
             py::arg("hierarchy"), py::arg("max_level") = py::none())
        .def_property_readonly("max_level", &Mesh::max_level)
        .def(
            "sample",
            [](const Mesh& mesh,
               const py::array_t<double, py::array::c_style | py::array::forcecast>& pts) {
                auto p = points_array(pts);
                const size_t n = static_cast<size_t>(p.shape(0));
                py::array_t<double> out(static_cast<py::ssize_t>(n));
                const double* in = p.data();
                double* o = out.mutable_data();
                {
                    py::gil_scoped_release release;
                    parallel_points(n, [&](size_t i) {
                        o[i] = mesh.sample({in[3 * i], in[3 * i + 1], in[3 * i + 2]});
                    });
                }
                return out;
            },
            py::arg("points"), "Interpolated values at (N, 3) world points; NaN outside.")
        .def(
            "containing_cells",
            [](const Mesh& mesh,
               const py::array_t<double, py::array::c_style | py::array::forcecast>& pts) {
                auto p = points_array(pts);
                const size_t n = static_cast<size_t>(p.shape(0));
                py::array_t<int32_t> out(static_cast<py::ssize_t>(n));
                const double* in = p.data();
                int32_t* o = out.mutable_data();
                {
                    py::gil_scoped_release release;
                    parallel_points(n, [&](size_t i) {
                        o[i] = mesh.containing_cells({in[3 * i], in[3 * i + 1], in[3 * i + 2]});
                    });
                }
                return out;
            },
            py::arg("points"), "How many cells of the mesh hold each point (tiling check).")
        .def("cell_counts",
             [](const Mesh& mesh) {
                 const CellCounts c = mesh.counts();
                 py::dict d;
                 d["dual_hexahedra"] = c.dual_hexahedra;
                 d["hexahedron"] = c.hexahedra;
                 d["prism"] = c.prisms;
                 d["pyramid"] = c.pyramids;
                 d["tetrahedron"] = c.tetrahedra;
                 d["other"] = c.other;
                 return d;
             })
        .def("volume", &Mesh::volume, py::call_guard<py::gil_scoped_release>())
        .def(
            "jacobian_range",
            [](const Mesh& mesh) {
                std::array<double, 2> r;
                {
                    py::gil_scoped_release release;
                    r = mesh.jacobian_range();
                }
                return py::make_tuple(r[0], r[1]);
            },
            "(min, max) Jacobian determinant over interior Gauss points of the stitch and "
            "border cells, in units of the cell volume of their level.")
        .def_property_readonly("memory_bytes", &Mesh::memory_bytes)
        .def_property_readonly("num_explicit_cells",
                               [](const Mesh& mesh) { return mesh.explicit_cells().size(); })
        .def_property_readonly("num_regular_regions",
                               [](const Mesh& mesh) { return mesh.regular_regions().size(); });
}

}  // namespace amrstitch::bindings
