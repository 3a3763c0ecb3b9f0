// The one header that pulls in pybind11 for the binding files.
#pragma once
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

namespace py = pybind11;

namespace hpfvva_py {
void bind_geometry(py::module_& m);
void bind_planner(py::module_& m);
void bind_models(py::module_& m);
void bind_controller(py::module_& m);
}  // namespace hpfvva_py
