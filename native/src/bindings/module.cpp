#include "bindings/bindings.h"

PYBIND11_MODULE(_core, m) {
    m.doc() = "amrstitch native core: AMR hierarchy, stitch mesh, cell-projection renderer";
    amrstitch::bindings::bind_errors(m);
    amrstitch::bindings::bind_hierarchy(m);
    amrstitch::bindings::bind_mesh(m);
    amrstitch::bindings::bind_camera(m);
    amrstitch::bindings::bind_transfer(m);
    amrstitch::bindings::bind_render(m);
}
