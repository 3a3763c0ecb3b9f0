#include "hpfvva/planner/sensing.hpp"
#include "pybind.hpp"

namespace hpfvva_py {
using namespace hpfvva;

namespace {
using Mask = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>;

// A per-node vector as a numpy array of the grid's shape (x, y[, z]).
template <class T>
py::array_t<T> grid_array(const Grid& g, const std::vector<T>& v) {
  std::vector<py::ssize_t> shape{static_cast<py::ssize_t>(g.shape[0]), static_cast<py::ssize_t>(g.shape[1])};
  if (g.dims == 3) shape.push_back(static_cast<py::ssize_t>(g.shape[2]));
  py::array_t<T> out(shape);
  std::copy(v.begin(), v.end(), out.mutable_data());
  return out;
}
}  // namespace

// Local sensing (planner/sensing.hpp): the sensor's settings and the vehicle's known map.
void bind_sensing(py::module_& m) {
  py::enum_<KnownState>(m, "KnownState", "What a known map holds of a node (KnownMap.state).")
      .value("unseen", kUnseen)
      .value("seen_free", kSeenFree)
      .value("seen_occupied", kSeenOccupied);
  py::class_<SensorSettings>(m, "SensorSettings", "Defaults are the C++ constructor's.")
      .def(py::init<>())
      .def_readwrite("range", &SensorSettings::range)
      .def_readwrite("fov", &SensorSettings::fov);
  py::class_<KnownMap>(m, "KnownMap", "What a sensing vehicle has seen of the grid's nodes.")
      .def(py::init([](const Grid& g, Mask truth) {
             return std::make_unique<KnownMap>(g, std::vector<std::uint8_t>(truth.data(), truth.data() + truth.size()));
           }),
           py::arg("grid"), py::arg("truth"))
      .def(
          "sense",
          [](KnownMap& k, const Vec3& p, const Vec3& heading, const SensorSettings& s, double t) {
            std::int64_t added = 0, occupied = 0, free = 0;
            {
              py::gil_scoped_release release;
              added = k.sense(p, heading, s, t, &occupied, &free);
            }
            return py::make_tuple(added, occupied, free);
          },
          py::arg("position"), py::arg("heading"), py::arg("settings"), py::arg("t"),
          "Look from position along heading at time t: (nodes that became known, of them occupied, free).")
      .def_property_readonly(
          "state", [](const KnownMap& k) { return grid_array(k.grid(), k.state()); },
          "Per node: 0 unseen, 1 seen free, 2 seen occupied (the grid's shape).")
      .def_property_readonly(
          "seen_time", [](const KnownMap& k) { return grid_array(k.grid(), k.seen_time()); },
          "Per node: the time it became known (-1: never).")
      .def_property_readonly("truth", [](const KnownMap& k) { return grid_array(k.grid(), k.truth()); })
      .def_property_readonly("grid", &KnownMap::grid)
      .def_property_readonly("known", &KnownMap::known)
      .def_property_readonly("known_fraction", &KnownMap::known_fraction)
      .def(
          "blocked",
          [](const KnownMap& k, bool unknown_is_obstacle) {
            const std::vector<std::uint8_t> b = k.blocked(unknown_is_obstacle);
            py::array_t<std::uint8_t> out(static_cast<py::ssize_t>(b.size()));
            std::copy(b.begin(), b.end(), out.mutable_data());
            return out;
          },
          py::arg("unknown_is_obstacle"), "The planner's extra obstacle nodes (flat, one per node).");
}

}  // namespace hpfvva_py
