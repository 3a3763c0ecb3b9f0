#include "pybind.hpp"

PYBIND11_MODULE(_core, m) {
  m.doc() = "hpfvva C++ core: the harmonic planners of section II and the virtual velocity attractor";
  hpfvva_py::bind_errors(m);
  auto geometry = m.def_submodule("geometry", "Grids and obstacle shapes (planner/grid.hpp, planner/geometry.hpp)");
  hpfvva_py::bind_geometry(geometry);
  auto planner = m.def_submodule("planner", "Eq. (1)-(4): problems, solver, field, kinematic path (planner/)");
  hpfvva_py::bind_planner(planner);
  hpfvva_py::bind_sensing(planner);
  auto control = m.def_submodule("control", "Eq. (5)-(18): models, reference fields, VVA, barrier, CVODE (control/)");
  hpfvva_py::bind_models(control);
  hpfvva_py::bind_wind(control);
  hpfvva_py::bind_control(control);
}
