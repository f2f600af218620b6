#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "bindings/bindings.h"
#include "core/transfer_function.h"

namespace py = pybind11;

namespace amrstitch::bindings {

void bind_transfer(py::module_& m) {
    py::class_<TransferFunction>(m, "TransferFunction", R"doc(
Base transfer function: an (K, 4) RGBA table sampled evenly over [vmin, vmax] (scale
"linear") or over [log10 vmin, log10 vmax] (scale "log"), linearly interpolated and
clamped outside. Alpha a is the opacity of a slab `unit` world units thick (default 1;
extinction tau = -ln(1 - a) / unit); colours are straight (not premultiplied) emission colours.
NaN data values are transparent.
)doc")
        .def(py::init([](py::array_t<double, py::array::c_style | py::array::forcecast> rgba,
                         double vmin, double vmax, const std::string& scale, double unit) {
                 if (rgba.ndim() != 2 || rgba.shape(1) != 4 || rgba.shape(0) < 1) {
                     throw py::value_error("rgba must have shape (K, 4) with K >= 1");
                 }
                 if (scale != "linear" && scale != "log") {
                     throw py::value_error("scale must be 'linear' or 'log'");
                 }
                 std::vector<std::array<double, 4>> t(static_cast<size_t>(rgba.shape(0)));
                 auto r = rgba.unchecked<2>();
                 for (py::ssize_t i = 0; i < rgba.shape(0); ++i) {
                     for (int k = 0; k < 4; ++k) t[static_cast<size_t>(i)][k] = r(i, k);
                 }
                 return TransferFunction(std::move(t), vmin, vmax, scale == "log", unit);
             }),
             py::arg("rgba"), py::arg("vmin"), py::arg("vmax"), py::arg("scale") = "linear",
             py::arg("unit") = 1.0)
        .def_property_readonly("unit", &TransferFunction::unit,
                               "World length that alpha refers to (slab thickness).")
        .def_property_readonly("vmin", &TransferFunction::vmin)
        .def_property_readonly("vmax", &TransferFunction::vmax)
        .def_property_readonly(
            "scale", [](const TransferFunction& tf) { return tf.log_scale() ? "log" : "linear"; })
        .def_property_readonly(
            "rgba",
            [](const TransferFunction& tf) {
                const auto& t = tf.table();
                py::array_t<double> out({static_cast<py::ssize_t>(t.size()), py::ssize_t(4)});
                auto w = out.mutable_unchecked<2>();
                for (size_t i = 0; i < t.size(); ++i) {
                    for (int k = 0; k < 4; ++k) w(static_cast<py::ssize_t>(i), k) = t[i][k];
                }
                return out;
            })
        .def(
            "__call__",
            [](const TransferFunction& tf,
               py::array_t<double, py::array::c_style | py::array::forcecast> values,
               double opacity, double saturation) {
                const LevelStyle s{opacity, saturation};
                const bool plain = opacity == 1.0 && saturation == 1.0;
                std::vector<py::ssize_t> shape(values.shape(), values.shape() + values.ndim());
                shape.push_back(4);
                py::array_t<double> out(shape);
                const double* in = values.data();
                double* o = out.mutable_data();
                for (py::ssize_t i = 0; i < values.size(); ++i) {
                    tf.lookup(in[i], o + 4 * i);
                    if (!plain) TransferFunction::apply_level(s, o + 4 * i);
                }
                return out;
            },
            py::arg("values"), py::arg("opacity") = 1.0, py::arg("saturation") = 1.0,
            "Straight RGBA (shape values.shape + (4,)) at data values, after a level's "
            "opacity and saturation weights.");
}

}  // namespace amrstitch::bindings
