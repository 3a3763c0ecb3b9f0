#include "hpfvva/control/wind.hpp"
#include "hpfvva/errors.hpp"
#include "pybind.hpp"

namespace hpfvva_py {
using namespace hpfvva;

// The moving air (control/wind.hpp): the Dryden settings struct and the wind field, vectorised over points
// and times.
void bind_wind(py::module_& m) {
  py::class_<DrydenSettings>(m, "DrydenSettings", "Defaults are the C++ constructor's.")
      .def(py::init<>())
      .def_readwrite("intensity", &DrydenSettings::intensity)
      .def_readwrite("length_scale", &DrydenSettings::length_scale)
      .def_readwrite("airspeed", &DrydenSettings::airspeed)
      .def_readwrite("period", &DrydenSettings::period)
      .def_readwrite("seed", &DrydenSettings::seed)
      .def_readwrite("t_end", &DrydenSettings::t_end);
  py::class_<WindField, std::shared_ptr<WindField>>(m, "WindField",
                                                    "w(P, t) = mean + spatial(P) + Dryden gust(t) (contract v2, Wind).")
      .def(py::init<const Eigen::Vector3d&>(), py::arg("mean") = Eigen::Vector3d::Zero())
      .def(
          "set_spatial",
          [](WindField& w, int dims, const Eigen::Vector3d& lower, const Eigen::Vector3d& spacing, PointArray wx,
             PointArray wy, PointArray wz) {
            std::array<std::int64_t, 3> shape{1, 1, 1};
            if (wx.ndim() != dims || wy.ndim() != dims || wz.ndim() != dims)
              throw SettingError(
                  "file", "wx, wy and wz must each have one axis per wind grid axis (" + std::to_string(dims) + ")");
            for (int k = 0; k < dims; ++k) {
              shape[k] = wx.shape(k);
              if (wy.shape(k) != wx.shape(k) || wz.shape(k) != wx.shape(k))
                throw SettingError("file", "wx, wy and wz must have the same shape");
            }
            auto vec = [](const PointArray& a) { return std::vector<double>(a.data(), a.data() + a.size()); };
            w.set_spatial(dims, lower, spacing, shape, vec(wx), vec(wy), vec(wz));
          },
          py::arg("dims"), py::arg("lower"), py::arg("spacing"), py::arg("wx"), py::arg("wy"), py::arg("wz"),
          "Node-centred values (arrays of `dims` axes, C order, x first), Catmull-Rom interpolated.")
      .def("set_turbulence", &WindField::set_turbulence, py::arg("settings"))
      .def(
          "with_turbulence",
          [](const WindField& w, const DrydenSettings& s) {
            auto out = std::make_shared<WindField>(w);
            out->set_turbulence(s);
            return out;
          },
          py::arg("settings"), "A copy of this wind (its mean and spatial part shared as values) with Dryden gusts.")
      .def_property_readonly("mean", &WindField::mean)
      .def_property_readonly("has_spatial", &WindField::has_spatial)
      .def_property_readonly("has_turbulence", &WindField::has_turbulence)
      .def_property_readonly("turbulence", &WindField::turbulence)
      .def_property_readonly("sample_period", &WindField::sample_period)
      .def_property_readonly("gust_axes", &WindField::gust_axes,
                             "Columns: the longitudinal, lateral and vertical gust axes in the world frame.")
      .def("known", &WindField::known, py::arg("position"))
      .def("known_gradient", &WindField::known_gradient, py::arg("position"))
      .def("gust", &WindField::gust, py::arg("t"))
      .def("at", &WindField::at, py::arg("position"), py::arg("t"))
      .def(
          "knowns",
          [](const WindField& w, PointArray pts) {
            if (pts.ndim() != 2 || pts.shape(1) != 3) throw std::invalid_argument("points must be an N x 3 array");
            const auto n = pts.shape(0);
            py::array_t<double> out({n, static_cast<py::ssize_t>(3)});
            auto p = pts.unchecked<2>();
            double* o = out.mutable_data();
            {
              py::gil_scoped_release release;
              for (py::ssize_t i = 0; i < n; ++i) {
                const Eigen::Vector3d v = w.known(Eigen::Vector3d(p(i, 0), p(i, 1), p(i, 2)));
                o[3 * i] = v[0], o[3 * i + 1] = v[1], o[3 * i + 2] = v[2];
              }
            }
            return out;
          },
          py::arg("points"), "mean + spatial at N points (N x 3).")
      .def(
          "gusts",
          [](const WindField& w, const std::vector<double>& t) {
            py::array_t<double> out({static_cast<py::ssize_t>(t.size()), static_cast<py::ssize_t>(3)});
            double* o = out.mutable_data();
            for (std::size_t i = 0; i < t.size(); ++i) {
              const Eigen::Vector3d v = w.gust(t[i]);
              o[3 * i] = v[0], o[3 * i + 1] = v[1], o[3 * i + 2] = v[2];
            }
            return out;
          },
          py::arg("t"), "The gust at each time (N x 3, world frame).")
      .def("max_known_speed", &WindField::max_known_speed)
      .def("gust_samples", &WindField::gust_samples,
           "Sample k (at t = k * sample_period) in the gust axes (longitudinal, lateral, vertical).");
}

}  // namespace hpfvva_py
