// The one header that pulls in pybind11 for the binding files. Each bind_*.cpp binds one header group of the
// core into its own submodule of hpfvva._core (geometry, planner, control); module.cpp registers them.
#pragma once
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

namespace py = pybind11;

namespace hpfvva_py {
void bind_errors(py::module_& m);
void bind_geometry(py::module_& m);
void bind_planner(py::module_& m);
void bind_sensing(py::module_& m);
void bind_models(py::module_& m);
void bind_wind(py::module_& m);
void bind_control(py::module_& m);

// N x cols float array, C order (converted before the GIL is released).
using PointArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
}  // namespace hpfvva_py
