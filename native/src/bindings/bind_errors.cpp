#include "bindings/bindings.h"
#include "core/hierarchy_error.h"

namespace py = pybind11;

namespace amrstitch::bindings {

void bind_errors(py::module_& m) {
    // A ValueError subclass, so generic callers can still catch ValueError.
    py::register_exception<HierarchyError>(m, "HierarchyError", PyExc_ValueError);
}

}  // namespace amrstitch::bindings
