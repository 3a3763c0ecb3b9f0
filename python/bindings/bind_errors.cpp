#include "hpfvva/errors.hpp"
#include "pybind.hpp"

namespace hpfvva_py {

// hpfvva::SettingError reaches Python as _core.SettingError (a ValueError) carrying `setting`, the settings
// member at fault, so that the front end maps it to a scenario key without reading the message.
void bind_errors(py::module_& m) {
  // Created once and kept for the interpreter's life (a borrowed handle: no destruction at exit).
  static py::handle setting_error = py::exception<hpfvva::SettingError>(m, "SettingError", PyExc_ValueError).release();
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const hpfvva::SettingError& e) {
      py::object err = py::reinterpret_borrow<py::object>(setting_error)(py::str(e.what()));
      err.attr("setting") = py::str(e.setting());
      PyErr_SetObject(setting_error.ptr(), err.ptr());
    }
  });
}

}  // namespace hpfvva_py
