#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <vector>

#include "bindings/bindings.h"
#include "core/dual_blocks.h"
#include "core/mesh.h"
#include "core/thread_pool.h"

namespace py = pybind11;

namespace amrstitch::bindings {
namespace {

using PointArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

size_t checked_points(const PointArray& pts) {
    if (pts.ndim() != 2 || pts.shape(1) != 3) throw py::value_error("points must be (N, 3)");
    return static_cast<size_t>(pts.shape(0));
}

// fn(i, point) for every row i of an (N, 3) array, in parallel, without the GIL.
template <typename Fn>
void for_points(const PointArray& pts, Fn fn) {
    const size_t n = checked_points(pts);
    const double* in = pts.data();
    py::gil_scoped_release release;
    // Chunks of points, so the work per scheduled item outweighs the scheduling.
    constexpr size_t kChunk = 512;
    parallel_for((n + kChunk - 1) / kChunk, 0, [&](size_t chunk, int) {
        for (size_t i = chunk * kChunk; i < std::min(n, (chunk + 1) * kChunk); ++i) {
            fn(i, Vec3{in[3 * i], in[3 * i + 1], in[3 * i + 2]});
        }
    });
}

// fn(point) for every row of an (N, 3) array, in parallel, without the GIL.
template <typename T, typename Fn>
py::array_t<T> map_points(const PointArray& pts, Fn fn) {
    py::array_t<T> out(static_cast<py::ssize_t>(checked_points(pts)));
    T* o = out.mutable_data();
    for_points(pts, [&](size_t i, const Vec3& p) { o[i] = fn(p); });
    return out;
}

}  // namespace

void bind_mesh(py::module_& m) {
    py::class_<Mesh, std::shared_ptr<Mesh>>(m, "Mesh", R"doc(
Dual cells and stitch cells of a hierarchy (DESIGN.md section 4).

Regular dual cells are kept implicit per box; stitch and border cells are stored as
eight vertex references. The interpolant is continuous across every level boundary.
)doc")
        .def(py::init([](std::shared_ptr<Hierarchy> h, py::object max_level, int threads) {
                 if (!h)
                     throw py::type_error(
                         "Mesh: hierarchy must be an amrstitch.Hierarchy, not None");
                 const int ml = max_level.is_none() ? -1 : max_level.cast<int>();
                 if (threads < 0 || threads > kMaxThreads)
                     throw py::value_error("Mesh: threads must be 0 (all cores) to " +
                                           std::to_string(kMaxThreads) + ", not " +
                                           std::to_string(threads));
                 py::gil_scoped_release release;
                 return std::make_shared<Mesh>(h, ml, threads);
             }),
             py::arg("hierarchy"), py::arg("max_level") = py::none(), py::arg("threads") = 0)
        .def_property_readonly("max_level", &Mesh::max_level)
        .def(
            "sample",
            [](const Mesh& mesh, const PointArray& pts) {
                const Hierarchy& h = mesh.hierarchy();
                return map_points<double>(
                    pts, [&](const Vec3& p) { return mesh.sample(h.to_frame(p)); });
            },
            py::arg("points"), "Interpolated values at (N, 3) world points; NaN outside.")
        .def(
            "sample_with_levels",
            [](const Mesh& mesh, const PointArray& pts) {
                const size_t n = checked_points(pts);
                py::array_t<double> values(static_cast<py::ssize_t>(n));
                py::array_t<int32_t> levels(static_cast<py::ssize_t>(n));
                double* v = values.mutable_data();
                int32_t* lv = levels.mutable_data();
                const Hierarchy& h = mesh.hierarchy();
                for_points(pts, [&](size_t i, const Vec3& p) {
                    int level = -1;
                    v[i] = mesh.sample(h.to_frame(p), &level);
                    lv[i] = level;
                });
                return py::make_tuple(values, levels);
            },
            py::arg("points"),
            "(values, levels) at (N, 3) world points: the interpolated value (NaN outside) "
            "and the level of the cell holding the point (-1 outside), whose opacity and "
            "saturation weights apply there.")
        .def(
            "containing_cells",
            [](const Mesh& mesh, const PointArray& pts) {
                const Hierarchy& h = mesh.hierarchy();
                return map_points<int32_t>(
                    pts, [&](const Vec3& p) { return mesh.containing_cells(h.to_frame(p)); });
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
                 d["folded_cubes_split"] = c.folded_cubes_split;
                 return d;
             })
        .def(
            "volume",
            [](const Mesh& mesh) {
                const double s = mesh.hierarchy().frame_scale();
                return mesh.volume() * s * s * s;
            },
            py::call_guard<py::gil_scoped_release>(), "Volume of the complete mesh (world units).")
        .def(
            "jacobian_range",
            [](const Mesh& mesh, bool boundary) {
                std::array<double, 2> r;
                {
                    py::gil_scoped_release release;
                    r = mesh.jacobian_range(boundary);
                }
                return py::make_tuple(r[0], r[1]);
            },
            py::arg("boundary") = false,
            "(min, max) Jacobian determinant of the stitch and border cells, in units of the "
            "cell volume of their level, over interior Gauss points (or, with boundary=True, "
            "a 5x5x5 grid that includes corners, edges and faces).")
        .def(
            "_explicit_cell_arrays",
            [](const Mesh& mesh) {
                const auto& cells = mesh.explicit_cells();
                const py::ssize_t n = static_cast<py::ssize_t>(cells.size());
                py::array_t<double> pos({n, py::ssize_t(8), py::ssize_t(3)});
                py::array_t<int64_t> info({n, py::ssize_t(7)});
                auto p = pos.mutable_unchecked<3>();
                auto q = info.mutable_unchecked<2>();
                for (py::ssize_t i = 0; i < n; ++i) {
                    const ExplicitCell& c = cells[static_cast<size_t>(i)];
                    const CellCorners cc = mesh.corners(c);
                    const Index3 cube = mesh.cube_of(c);
                    for (py::ssize_t k = 0; k < 8; ++k) {
                        const Vec3 w =
                            mesh.hierarchy().to_world(cc.position[static_cast<size_t>(k)]);
                        for (py::ssize_t a = 0; a < 3; ++a) p(i, k, a) = w[static_cast<size_t>(a)];
                    }
                    q(i, 0) = c.level;
                    q(i, 1) = static_cast<int64_t>(c.shape);
                    q(i, 2) = c.split();
                    q(i, 3) = c.removed_at;
                    for (int a = 0; a < 3; ++a) q(i, 4 + a) = cube[static_cast<size_t>(a)];
                }
                return py::make_tuple(pos, info);
            },
            "Diagnostics: corner positions (N, 8, 3) and (level, shape, split, removed_at, "
            "cube) of every explicit cell.")
        .def_property_readonly("memory_bytes", &Mesh::memory_bytes)
        .def_property_readonly(
            "dual_block_bytes",
            [](const Mesh& self) {
                py::gil_scoped_release release;
                return self.dual_blocks().memory_bytes();
            },
            "Bytes of the render-time dual blocks (box borders with gathered corner values), "
            "built on first use; not part of memory_bytes.")
        .def_property_readonly("num_explicit_cells",
                               [](const Mesh& mesh) { return mesh.explicit_cells().size(); })
        .def_property_readonly("num_regular_regions",
                               [](const Mesh& mesh) { return mesh.regular_regions().size(); });
}

}  // namespace amrstitch::bindings
