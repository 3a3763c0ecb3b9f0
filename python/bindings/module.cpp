#include "pybind.hpp"

PYBIND11_MODULE(_core, m) {
  m.doc() = "hpfvva C++ core: harmonic potential planner and virtual velocity attractor";
  hpfvva_py::bind_geometry(m);
  hpfvva_py::bind_planner(m);
  hpfvva_py::bind_models(m);
  hpfvva_py::bind_controller(m);
}
