#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <memory>

#include "bindings/bindings.h"
#include "bindings/interruptible.h"
#include "core/renderer.h"

namespace py = pybind11;

namespace amrstitch::bindings {
namespace {

RenderSettings make_settings(const std::vector<double>& opacity,
                             const std::vector<double>& saturation, const std::string& order,
                             int samples, const std::string& mapping, int threads, int tile_size,
                             const std::vector<double>& background,
                             const std::vector<int>& debug_pixel, bool check_watertight) {
    RenderSettings s;
    s.check_watertight = check_watertight;
    if (debug_pixel.size() == 2) {
        s.debug_x = debug_pixel[0];
        s.debug_y = debug_pixel[1];
    }
    const size_t n = std::max(opacity.size(), saturation.size());
    s.levels.resize(n);
    for (size_t l = 0; l < n; ++l) {
        if (l < opacity.size()) s.levels[l].opacity = opacity[l];
        if (l < saturation.size()) s.levels[l].saturation = saturation[l];
    }
    if (order == "top-down") {
        s.order = PassOrder::TopDown;
    } else if (order == "bottom-up") {
        s.order = PassOrder::BottomUp;
    } else {
        throw py::value_error("order must be 'top-down' or 'bottom-up'");
    }
    if (mapping == "linear") {
        s.mapping = Mapping::Linear;
    } else if (mapping == "exact") {
        s.mapping = Mapping::Exact;
    } else {
        throw py::value_error("mapping must be 'linear' or 'exact'");
    }
    if (background.size() != 4) throw py::value_error("background must have 4 values");
    for (int k = 0; k < 4; ++k) s.background[k] = background[static_cast<size_t>(k)];
    s.samples_per_cell = samples;
    s.threads = threads;
    s.tile_size = tile_size;
    return s;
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
    d["peak_segment_bytes"] = s.peak_segment_bytes;
    d["bin_bytes"] = s.bin_bytes;
    d["seconds"] = s.seconds;
    return d;
}

}  // namespace

void bind_render(py::module_& m) {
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

    py::class_<Renderer>(m, "Renderer", "Low-level renderer; use amrstitch.render().")
        .def(py::init([](const Mesh& mesh, const Camera& camera, const TransferFunction& tf,
                         const std::vector<double>& opacity, const std::vector<double>& saturation,
                         const std::string& order, int samples, const std::string& mapping,
                         int threads, int tile_size, const std::vector<double>& background,
                         const std::vector<int>& debug_pixel, bool check_watertight) {
                 return std::make_unique<Renderer>(
                     mesh, camera, tf,
                     make_settings(opacity, saturation, order, samples, mapping, threads, tile_size,
                                   background, debug_pixel, check_watertight));
             }),
             py::arg("mesh"), py::arg("camera"), py::arg("tf"),
             py::arg("level_opacity") = std::vector<double>{},
             py::arg("level_saturation") = std::vector<double>{}, py::arg("order") = "top-down",
             py::arg("samples_per_cell") = 2, py::arg("mapping") = "linear", py::arg("threads") = 0,
             py::arg("tile_size") = 32, py::arg("background") = std::vector<double>{0, 0, 0, 0},
             py::arg("debug_pixel") = std::vector<int>{}, py::arg("check_watertight") = false,
             py::keep_alive<1, 2>())
        .def_property_readonly("num_passes", &Renderer::num_passes)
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
                auto* buf = new std::vector<float>(std::move(res.image));
                py::capsule owner(buf, [](void* p) { delete static_cast<std::vector<float>*>(p); });
                py::array_t<float> image({static_cast<py::ssize_t>(r.height()),
                                          static_cast<py::ssize_t>(r.width()), py::ssize_t(4)},
                                         buf->data(), owner);
                py::dict stats = stats_dict(res.stats);
                if (!res.debug_segments.empty()) {
                    py::list segs;
                    for (const Segment& sg : res.debug_segments) {
                        segs.append(
                            py::make_tuple(sg.t0, sg.t1, sg.T, sg.E[0], sg.flags, sg.source));
                    }
                    stats["debug_segments"] = segs;
                }
                return py::make_tuple(image, py::tuple(py::cast(res.levels)), stats);
            },
            py::arg("index"), py::arg("control") = nullptr);
}

}  // namespace amrstitch::bindings
