#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <sstream>

#include "bindings/bindings.h"
#include "core/hierarchy.h"
#include "core/hierarchy_error.h"

namespace py = pybind11;

namespace amrstitch::bindings {
namespace {

Vec3 three(const py::object& obj, const char* what) {
    if (py::isinstance<py::float_>(obj) || py::isinstance<py::int_>(obj)) {
        const double v = obj.cast<double>();
        return {v, v, v};
    }
    std::vector<double> v;
    try {
        v = obj.cast<std::vector<double>>();
    } catch (const py::cast_error&) {
        throw HierarchyError(std::string(what) + " must be a number or three numbers");
    }
    if (v.size() != 3) throw HierarchyError(std::string(what) + " must have one or three values");
    return {v[0], v[1], v[2]};
}

// Three integer indices; `where` names the box in the error.
Index3 index3(const py::handle& obj, const std::string& where) {
    std::vector<int64_t> v;
    try {
        v = obj.cast<std::vector<int64_t>>();
    } catch (const py::cast_error&) {
        throw HierarchyError(where + ": corner " + py::repr(obj).cast<std::string>() +
                             " is not three integers within int64");
    }
    if (v.size() != 3) throw HierarchyError(where + ": box corners must have three indices");
    return {v[0], v[1], v[2]};
}

std::vector<int64_t> integer_ratios(const std::vector<double>& ratios, const std::string& source) {
    std::vector<int64_t> out;
    for (size_t l = 0; l < ratios.size(); ++l) {
        const double r = ratios[l];
        if (!std::isfinite(r) || r != std::floor(r) || r < 2) {
            std::ostringstream s;
            s << source << ": level " << l << ": refinement ratio " << r
              << " is not an integer >= 2";
            throw HierarchyError(s.str());
        }
        out.push_back(static_cast<int64_t>(r));
    }
    return out;
}

ValueStorage value_storage(const std::string& dtype, const std::string& source) {
    if (dtype == "float64") return ValueStorage::Float64;
    if (dtype == "float32") return ValueStorage::Float32;
    throw HierarchyError(source + ": dtype '" + dtype +
                         "' is not a value storage (give 'float64' or 'float32')");
}

bool is_float32(const py::handle& obj) {
    return py::isinstance<py::array>(obj) &&
           py::reinterpret_borrow<py::array>(obj).dtype().is(py::dtype::of<float>());
}

// Checks one box's array against the box and copies it into the builder as T values.
template <typename T>
void add_array(HierarchyBuilder& builder, int level, const IndexBox& box, const py::handle& obj,
               const std::string& where) {
    py::array_t<T, py::array::forcecast> arr = py::array_t<T, py::array::forcecast>::ensure(obj);
    if (!arr) throw HierarchyError(where + ": data is not a numeric array");
    if (arr.ndim() != 3 || arr.shape(0) != box.extent(0) || arr.shape(1) != box.extent(1) ||
        arr.shape(2) != box.extent(2)) {
        std::ostringstream s;
        s << where << ": array shape (";
        for (py::ssize_t d = 0; d < arr.ndim(); ++d) s << (d ? ", " : "") << arr.shape(d);
        s << ") does not match the box (" << box.extent(0) << ", " << box.extent(1) << ", "
          << box.extent(2) << ")";
        throw HierarchyError(s.str());
    }
    // Element strides must be whole elements (a field of a packed structured array is
    // not, nor is a misaligned view): copy such arrays into a C-ordered one.
    constexpr auto size = static_cast<py::ssize_t>(sizeof(T));
    const auto aligned = [&] {
        if (reinterpret_cast<uintptr_t>(arr.data()) % alignof(T) != 0) return false;
        for (int d = 0; d < 3; ++d) {
            if (arr.strides(d) % size != 0) return false;
        }
        return true;
    };
    if (!aligned()) {
        // np.array copies into fresh (aligned) memory; ascontiguousarray would keep a
        // contiguous but misaligned view as it is.
        py::object copy = py::module_::import("numpy").attr("array")(
            arr, py::arg("dtype") = py::dtype::of<T>(), py::arg("order") = "C");
        arr = py::array_t < T, py::array::c_style | py::array::forcecast > ::ensure(copy);
    }
    const Index3 strides{arr.strides(0) / size, arr.strides(1) / size, arr.strides(2) / size};
    builder.add_box(level, box, arr.data(), strides);
}

std::shared_ptr<Hierarchy> from_arrays(const py::object& origin, const py::object& dx0,
                                       const std::vector<double>& ratios, const py::iterable& boxes,
                                       const py::object& domain, const std::string& source,
                                       const std::string& field,
                                       const std::vector<std::string>& fields, double time,
                                       const py::object& frame_corner, const std::string& dtype,
                                       const py::object& cells) {
    const ValueStorage storage = value_storage(dtype, source);
    HierarchyInfo info;
    info.source = source;
    info.field = field;
    info.fields = fields.empty() ? std::vector<std::string>{field} : fields;
    info.time = time;
    IndexBox domain0;
    if (!domain.is_none()) {
        auto d = domain.cast<py::sequence>();
        if (d.size() != 2) throw HierarchyError(source + ": domain must be (lo, hi)");
        domain0 = {index3(d[0], source + ": domain"), index3(d[1], source + ": domain")};
    }
    HierarchyBuilder builder(three(origin, "origin"), three(dx0, "dx0"),
                             integer_ratios(ratios, source), domain0, info, storage);
    if (!frame_corner.is_none()) {
        builder.set_frame_corner(index3(frame_corner, source + ": frame_corner"));
    }
    if (!cells.is_none()) {
        const auto n = cells.cast<int64_t>();  // a hint: nothing to reserve unless positive
        if (n > 0) builder.reserve(static_cast<size_t>(n));
    }
    std::vector<int> per_level;
    for (const py::handle& item : boxes) {
        if (!py::isinstance<py::sequence>(item) || py::len(item) != 4) {
            throw HierarchyError(source + ": each box is (level, lo, hi, array)");
        }
        auto t = item.cast<py::sequence>();
        int level = -1;
        try {
            level = t[0].cast<int>();
        } catch (const py::cast_error&) {
            throw HierarchyError(source + ": box level " + py::repr(t[0]).cast<std::string>() +
                                 " is not an integer");
        }
        if (level < 0 || level > 64) {
            throw HierarchyError(source + ": level " + std::to_string(level) + " out of range");
        }
        if (per_level.size() <= static_cast<size_t>(level)) per_level.resize(level + 1, 0);
        const int index = per_level[static_cast<size_t>(level)]++;
        const std::string at =
            source + ": level " + std::to_string(level) + " box " + std::to_string(index);
        const IndexBox box{index3(t[1], at), index3(t[2], at)};
        std::ostringstream where;
        where << source << ": level " << level << " box " << index << " " << to_string(box);
        for (int a = 0; a < 3; ++a) {
            // Before anything computes extents, which could overflow near the int64 limits.
            if (box.lo[a] < -kMaxIndex || box.lo[a] > kMaxIndex || box.hi[a] < -kMaxIndex ||
                box.hi[a] > kMaxIndex) {
                throw HierarchyError(where.str() + ": indices beyond +-2^60 are not supported");
            }
        }
        if (box.empty()) throw HierarchyError(where.str() + ": empty box (hi < lo)");
        // float32 data goes to float32 storage as it is; everything else is read as doubles
        // (float32 storage then rounds each value, checking its range).
        const py::object data = t[3];
        if (storage == ValueStorage::Float32 && is_float32(data)) {
            add_array<float>(builder, level, box, data, where.str());
        } else {
            add_array<double>(builder, level, box, data, where.str());
        }
    }
    py::gil_scoped_release release;
    return builder.finish();
}

py::array boxes_array(const Hierarchy& h, int l) {
    const Level& lev = h.level(l);
    py::array_t<int64_t> out(
        {static_cast<py::ssize_t>(lev.boxes.size()), py::ssize_t(2), py::ssize_t(3)});
    auto w = out.mutable_unchecked<3>();
    for (size_t b = 0; b < lev.boxes.size(); ++b) {
        for (int a = 0; a < 3; ++a) {
            w(static_cast<py::ssize_t>(b), 0, a) = lev.boxes[b].lo[a];
            w(static_cast<py::ssize_t>(b), 1, a) = lev.boxes[b].hi[a];
        }
    }
    return out;
}

int checked_level(const Hierarchy& h, int l) {
    if (l < 0 || l >= h.num_levels()) {
        throw py::index_error("level " + std::to_string(l) + " out of range (" +
                              std::to_string(h.num_levels()) + " levels)");
    }
    return l;
}

}  // namespace

void bind_hierarchy(py::module_& m) {
    py::class_<Hierarchy, std::shared_ptr<Hierarchy>>(m, "Hierarchy", R"doc(
An immutable, validated AMR hierarchy holding one cell-centred field.

Cell (i, j, k) of level l spans origin + (i, j, k) * dx(l) to origin + (i+1, j+1, k+1) * dx(l).
NaN values mean "no data" (rendered transparent); infinities are rejected.
)doc")
        .def_static("from_arrays", &from_arrays, py::arg("origin"), py::arg("dx0"),
                    py::arg("ratios"), py::arg("boxes"), py::kw_only(),
                    py::arg("domain") = py::none(), py::arg("source") = "<arrays>",
                    py::arg("field") = "value", py::arg("fields") = std::vector<std::string>{},
                    py::arg("time") = 0.0, py::arg("frame_corner") = py::none(),
                    py::arg("dtype") = "float64", py::arg("cells") = py::none(),
                    "Build from a list of (level, lo, hi, array); lo/hi are inclusive indices "
                    "of the level, array has shape (nx, ny, nz), x first. domain is the "
                    "physical domain (lo, hi) in level-0 indices (default: bounding box of "
                    "level 0). frame_corner: the level-0 index whose low corner the mesh "
                    "computes from (default: the domain's low corner); a part of a larger "
                    "hierarchy given the whole one's corner renders bit for bit like it. "
                    "dtype: 'float64' (default) or 'float32', how the values are stored; "
                    "float32 halves their memory, rounding float64 data to float32 (a value "
                    "beyond float32's range is an error), and renders exactly what a float64 "
                    "hierarchy of the rounded values renders. boxes may be any iterable (a "
                    "generator that reads each box as it is asked for keeps one box's array "
                    "alive at a time); cells, when given, is their total number of cells, so "
                    "the values are allocated once.")
        .def_property_readonly("num_levels", &Hierarchy::num_levels)
        .def_property_readonly("ratios",
                               [](const Hierarchy& h) {
                                   std::vector<int64_t> r;
                                   for (int l = 0; l + 1 < h.num_levels(); ++l)
                                       r.push_back(h.level(l).ratio_to_finer);
                                   return r;
                               })
        .def_property_readonly("origin",
                               [](const Hierarchy& h) {
                                   const Vec3& o = h.world_origin();
                                   return py::make_tuple(o[0], o[1], o[2]);
                               })
        .def(
            "dx",
            [](const Hierarchy& h, int l) {
                const Vec3& d = h.level(checked_level(h, l)).world_dx;
                return py::make_tuple(d[0], d[1], d[2]);
            },
            py::arg("level"))
        .def(
            "domain",
            [](const Hierarchy& h, int l) {
                const IndexBox& d = h.level(checked_level(h, l)).domain;
                return py::make_tuple(py::make_tuple(d.lo[0], d.lo[1], d.lo[2]),
                                      py::make_tuple(d.hi[0], d.hi[1], d.hi[2]));
            },
            py::arg("level"), "The physical domain (lo, hi) in the level's indices.")
        .def(
            "boxes", [](const Hierarchy& h, int l) { return boxes_array(h, checked_level(h, l)); },
            py::arg("level"), "(n, 2, 3) int64 array of inclusive lo/hi per box.")
        .def(
            "num_boxes",
            [](const Hierarchy& h, int l) { return h.level(checked_level(h, l)).boxes.size(); },
            py::arg("level"))
        .def(
            "data",
            [](py::object self, int l, int b) {
                const Hierarchy& h = self.cast<const Hierarchy&>();
                const Level& lev = h.level(checked_level(h, l));
                if (b < 0 || static_cast<size_t>(b) >= lev.boxes.size()) {
                    throw py::index_error("box " + std::to_string(b) + " out of range");
                }
                const IndexBox& box = lev.boxes[static_cast<size_t>(b)];
                const py::ssize_t nx = box.extent(0), ny = box.extent(1), nz = box.extent(2);
                const BoxValues values = h.box_values(l, b);
                const py::ssize_t e = values.f32 ? sizeof(float) : sizeof(double);
                const py::dtype type =
                    values.f32 ? py::dtype::of<float>() : py::dtype::of<double>();
                const void* data = values.f32 ? static_cast<const void*>(values.f32)
                                              : static_cast<const void*>(values.f64);
                py::array view(type, {nx, ny, nz}, {e, e * nx, e * nx * ny}, data, self);
                py::detail::array_proxy(view.ptr())->flags &=
                    ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
                return view;
            },
            py::arg("level"), py::arg("box"),
            "Read-only view (nx, ny, nz), x first, of one box's values, in the "
            "hierarchy's dtype.")
        .def_property_readonly(
            "dtype",
            [](const Hierarchy& h) {
                return h.storage() == ValueStorage::Float32 ? "float32" : "float64";
            },
            "How the values are stored: 'float64' or 'float32'.")
        .def_property_readonly("field", [](const Hierarchy& h) { return h.info().field; })
        .def_property_readonly("fields", [](const Hierarchy& h) { return h.info().fields; })
        .def_property_readonly("time", [](const Hierarchy& h) { return h.info().time; })
        .def_property_readonly("source", [](const Hierarchy& h) { return h.info().source; })
        .def_property_readonly(
            "value_range",
            [](const Hierarchy& h) { return py::make_tuple(h.value_min(), h.value_max()); },
            "(min, max) over all finite values.")
        .def_property_readonly("num_cells", &Hierarchy::num_cells)
        .def_property_readonly("memory_bytes", &Hierarchy::memory_bytes)
        .def("__repr__", [](const Hierarchy& h) {
            std::ostringstream s;
            s << "<amrstitch.Hierarchy '" << h.info().source << "' field '" << h.info().field
              << "', " << h.num_levels() << " levels, " << h.num_cells() << " cells>";
            return s.str();
        });
}

}  // namespace amrstitch::bindings
