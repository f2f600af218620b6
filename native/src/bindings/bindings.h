// One binding function per bound class; module.cpp calls them in order.
#pragma once

#include <pybind11/pybind11.h>

namespace amrstitch::bindings {

void bind_errors(pybind11::module_& m);
void bind_hierarchy(pybind11::module_& m);
void bind_mesh(pybind11::module_& m);
void bind_camera(pybind11::module_& m);
void bind_transfer(pybind11::module_& m);
void bind_render(pybind11::module_& m);

}  // namespace amrstitch::bindings
