#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "bindings/bindings.h"
#include "bindings/interruptible.h"
#include "core/renderer.h"
#include "core/view_levels.h"

namespace py = pybind11;

namespace amrstitch::bindings {
namespace {

// A per-pixel ray limit (H, W) as a flat vector; None clears it.
std::vector<double> pixel_array(const py::object& a, const char* name) {
    if (a.is_none()) return {};
    auto arr = py::array_t < double, py::array::c_style | py::array::forcecast > ::ensure(a);
    if (!arr || arr.ndim() != 2) {
        throw py::value_error(std::string(name) + " must be a 2D (height, width) float array");
    }
    const double* p = arr.data();
    std::vector<double> out(p, p + arr.size());
    for (double t : out) {
        if (std::isnan(t)) throw py::value_error(std::string(name) + " contains NaN");
    }
    return out;
}

// A numpy array that owns the vector's buffer (no copy).
template <typename T>
py::array owned_array(std::vector<T>&& v, const std::vector<py::ssize_t>& shape) {
    auto* buf = new std::vector<T>(std::move(v));
    py::capsule owner(buf, [](void* p) { delete static_cast<std::vector<T>*>(p); });
    return py::array_t<T>(shape, buf->data(), owner);
}

py::dict stats_dict(const PassStats& s) {
    py::dict d;
    // Not counted unless checked: None rather than a 0 nobody verified.
    d["unchained_pixels"] =
        s.watertight_checked ? py::object(py::int_(s.unchained_pixels)) : py::object(py::none());
    d["segments"] = s.segments;
    d["cell_crossings"] = s.cell_crossings;
    d["shaded_crossings"] = s.shaded_crossings;
    d["cells_projected"] = s.cells_projected;
    d["regions"] = s.regions;
    d["dual_blocks"] = s.dual_blocks;
    d["explicit_cells"] = s.explicit_cells;
    d["culled_cells"] = s.culled_cells;
    d["unseen_cells"] = s.unseen_cells;
    d["peak_segment_bytes"] = s.peak_segment_bytes;
    d["bin_bytes"] = s.bin_bytes;
    d["reused_segments"] = s.reused_segments;
    d["reused_tiles"] = s.reused_tiles;
    d["reuse_bytes"] = s.reuse_bytes;
    d["seconds"] = s.seconds;
    return d;
}

}  // namespace

void bind_render(py::module_& m) {
    py::enum_<PassOrder>(m, "PassOrder", "Order of the progressive passes.")
        .value("TOP_DOWN", PassOrder::TopDown)
        .value("BOTTOM_UP", PassOrder::BottomUp);
    py::enum_<Mapping>(m, "Mapping", "How cube parameters along a ray are found in a cell.")
        .value("LINEAR", Mapping::Linear)
        .value("EXACT", Mapping::Exact);
    py::enum_<Faces>(m, "Faces", "How rays meet the faces of stitch and border cells.")
        .value("TRIANGLES", Faces::Triangles)
        .value("EXACT", Faces::Exact);
    py::enum_<Integration>(m, "Integration", "How a cell crossing is integrated.")
        .value("SAMPLES", Integration::Samples)
        .value("PREINTEGRATED", Integration::Preintegrated);

    py::class_<RenderSettings>(m, "RenderSettings",
                               "Everything a render is configured with; see amrstitch.render().")
        .def(py::init<>())
        .def_property(
            "level_opacity",
            [](const RenderSettings& s) {
                std::vector<double> v;
                for (const LevelStyle& l : s.levels) v.push_back(l.opacity);
                return v;
            },
            [](RenderSettings& s, const std::vector<double>& v) {
                if (s.levels.size() < v.size()) s.levels.resize(v.size());
                for (size_t l = 0; l < v.size(); ++l) s.levels[l].opacity = v[l];
            })
        .def_property(
            "level_saturation",
            [](const RenderSettings& s) {
                std::vector<double> v;
                for (const LevelStyle& l : s.levels) v.push_back(l.saturation);
                return v;
            },
            [](RenderSettings& s, const std::vector<double>& v) {
                if (s.levels.size() < v.size()) s.levels.resize(v.size());
                for (size_t l = 0; l < v.size(); ++l) s.levels[l].saturation = v[l];
            })
        .def_readwrite("order", &RenderSettings::order)
        .def_readwrite("samples_per_cell", &RenderSettings::samples_per_cell)
        .def_readwrite("mapping", &RenderSettings::mapping)
        .def_readwrite("faces", &RenderSettings::faces)
        .def_readwrite("integration", &RenderSettings::integration)
        .def_readwrite("threads", &RenderSettings::threads)
        .def_readwrite("tile_size", &RenderSettings::tile_size)
        .def_readwrite("background", &RenderSettings::background)
        .def_readwrite("check_watertight", &RenderSettings::check_watertight)
        .def_readwrite("double_image", &RenderSettings::double_image,
                       "Images in float64 instead of float32 (for compositing renders).")
        .def_readwrite("reuse_bytes", &RenderSettings::reuse_bytes,
                       "Memory for the segments a pass keeps for the next (0: no reuse).")
        .def_readwrite("max_level", &RenderSettings::max_level,
                       "Finest level rendered (-1: the mesh's finest).")
        .def_readwrite("min_cell_pixels", &RenderSettings::min_cell_pixels,
                       "Leave out the levels whose cells all appear smaller than this many "
                       "pixels, with every finer level (0: keep all).")
        .def_property(
            "debug_pixel",
            [](const RenderSettings& s) -> py::object {
                if (s.debug_x < 0) return py::none();
                return py::make_tuple(s.debug_x, s.debug_y);
            },
            [](RenderSettings& s, const py::object& p) {
                if (p.is_none()) {
                    s.debug_x = s.debug_y = -1;
                    return;
                }
                const auto xy = p.cast<std::array<int, 2>>();
                s.debug_x = xy[0];
                s.debug_y = xy[1];
            })
        .def_property(
            "clip_box",
            [](const RenderSettings& s) -> py::object {
                if (!s.range.has_box) return py::none();
                return py::make_tuple(py::cast(s.range.box_lo), py::cast(s.range.box_hi));
            },
            [](RenderSettings& s, const py::object& b) {
                if (b.is_none()) {
                    s.range.has_box = false;
                    return;
                }
                const auto lohi = b.cast<std::array<Vec3, 2>>();
                s.range.has_box = true;
                s.range.box_lo = lohi[0];
                s.range.box_hi = lohi[1];
            },
            "Axis-aligned world box ((x0, y0, z0), (x1, y1, z1)) each ray is limited to, or "
            "None.")
        .def(
            "set_ray_range",
            [](RenderSettings& s, const py::object& near, const py::object& far) {
                s.range.near = pixel_array(near, "t_near");
                s.range.far = pixel_array(far, "t_far");
            },
            py::arg("t_near"), py::arg("t_far"),
            "Per-pixel limits (H, W) on t along each camera ray (None: no limit).");

    py::class_<RenderControl, std::shared_ptr<RenderControl>>(m, "RenderControl", R"doc(
Cancel a running render from another thread and read its progress. cancel() stops the
current pass between tiles; the render iterator then ends without yielding that pass
and `cancelled` is True.
)doc")
        .def(py::init<>())
        .def("cancel", [](RenderControl& c) { c.cancel = true; })
        .def_property_readonly("cancelled", [](const RenderControl& c) { return c.cancel.load(); })
        .def_property_readonly(
            "progress", [](const RenderControl& c) { return c.progress.load(); },
            "Fraction (0..1) of the current pass's tiles done.");

    m.def(
        "level_cell_pixels",
        [](const Mesh& mesh, const Camera& camera) {
            const Hierarchy& h = mesh.hierarchy();
            py::gil_scoped_release release;
            return level_cell_pixels(h, camera_in_mesh_frame(camera, h, mesh.max_level()),
                                     mesh.max_level());
        },
        py::arg("mesh"), py::arg("camera"),
        "Per level of the mesh: the largest size, in pixels, a cell edge of that level has "
        "in this view (0: no box visible, inf: a box reaches the eye plane).");
    m.def("finest_level_for_view", &finest_level_for_view, py::arg("cell_pixels"),
          py::arg("min_cell_pixels"),
          "The finest level l whose levels 1..l all have cell_pixels >= min_cell_pixels.");

    py::class_<Renderer>(m, "Renderer", "Low-level renderer; use amrstitch.render().")
        .def(py::init<const Mesh&, const Camera&, const TransferFunction&, RenderSettings>(),
             py::arg("mesh"), py::arg("camera"), py::arg("tf"), py::arg("settings"),
             py::keep_alive<1, 2>())
        .def_property_readonly("num_passes", &Renderer::num_passes)
        .def_property_readonly("finest_level", &Renderer::finest_level,
                               "The finest level rendered (settings may leave levels out).")
        .def_property_readonly(
            "level_cell_pixels", &Renderer::level_cell_pixels,
            "With min_cell_pixels > 0, per level up to the mesh's finest (or max_level): the "
            "largest size, in pixels, a cell edge of that level has in this view (0: no box "
            "visible, inf: a box reaches the eye plane); empty otherwise.")
        .def("pass_levels", &Renderer::pass_levels, py::arg("index"))
        .def(
            "render_pass",
            [](const Renderer& r, int index, std::shared_ptr<RenderControl> control) -> py::object {
                if (index < 0 || index >= r.num_passes()) {
                    throw py::index_error("pass index out of range");
                }
                // Ctrl-C cancels the pass and raises KeyboardInterrupt (interruptible.h).
                if (!control) control = std::make_shared<RenderControl>();
                PassResult res = run_interruptible(
                    control->cancel, [&] { return r.render_pass(index, control.get()); });
                if (!res.complete) return py::none();
                const std::vector<py::ssize_t> shape{static_cast<py::ssize_t>(r.height()),
                                                     static_cast<py::ssize_t>(r.width()),
                                                     py::ssize_t(4)};
                py::array image = res.image64.empty() ? owned_array(std::move(res.image), shape)
                                                      : owned_array(std::move(res.image64), shape);
                py::dict stats = stats_dict(res.stats);
                if (!res.debug_segments.empty()) {
                    py::list segs;
                    for (size_t k = 0; k < res.debug_segments.size(); ++k) {
                        const Segment& sg = res.debug_segments[k];
                        const auto& item = res.debug_items[k];
                        segs.append(py::make_tuple(sg.t0, sg.t1, sg.T, sg.E[0], sg.flags, sg.source,
                                                   item.first, item.second));
                    }
                    stats["debug_segments"] = segs;
                }
                return py::make_tuple(image, py::tuple(py::cast(res.levels)), stats);
            },
            py::arg("index"), py::arg("control") = nullptr);
}

}  // namespace amrstitch::bindings
