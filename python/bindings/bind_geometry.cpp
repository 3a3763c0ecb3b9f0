#include "hpfvva/planner/geometry.hpp"
#include "hpfvva/planner/grid.hpp"
#include "hpfvva/planner/octomap_io.hpp"
#include "hpfvva/numerics/xfloat.hpp"
#include "pybind.hpp"

namespace hpfvva_py {
using namespace hpfvva;

void bind_geometry(py::module_& m) {
  py::class_<Grid>(m, "Grid")
      .def_static("from_box", &Grid::from_box, py::arg("dims"), py::arg("lower"), py::arg("upper"), py::arg("spacing"),
                  "The node grid of a box; SettingError('spacing') when the spacing does not divide an extent.")
      .def_readonly("dims", &Grid::dims)
      .def_readonly("lower", &Grid::lower)
      .def_readonly("upper", &Grid::upper)
      .def_readonly("spacing", &Grid::spacing)
      .def_property_readonly("shape",
                             [](const Grid& g) -> py::tuple {
                               if (g.dims == 2) return py::make_tuple(g.shape[0], g.shape[1]);
                               return py::make_tuple(g.shape[0], g.shape[1], g.shape[2]);
                             })
      .def_property_readonly("size", &Grid::size)
      .def_property_readonly("tie", &Grid::tie, "Distances within this of a threshold count as on it.")
      .def("__repr__", [](const Grid& g) {
        std::string s = "Grid(" + std::to_string(g.shape[0]) + " x " + std::to_string(g.shape[1]);
        if (g.dims == 3) s += " x " + std::to_string(g.shape[2]);
        return s + " nodes, spacing " + std::to_string(g.spacing) + ")";
      });
  m.attr("XFLOAT_SHIFT") = XFloat::kShift;
  m.def("estimate_plan_memory", &estimate_plan_memory, py::arg("dims"), py::arg("shape"), py::arg("multigrid") = false,
        "Rough peak memory in bytes of planning on a grid of this shape (nodes per axis, 3 entries), with the direct "
        "solver or with multigrid.");

  py::class_<Shape, std::shared_ptr<Shape>>(m, "Shape")
      .def("signed_distance", &Shape::signed_distance, py::arg("point"))
      .def_property_readonly("kind", &Shape::kind)
      .def("__repr__", [](const Shape& s) { return "<Shape " + s.kind() + ">"; });
  py::class_<BoxShape, Shape, std::shared_ptr<BoxShape>>(m, "BoxShape")
      .def(py::init<int, const Vec3&, const Vec3&>(), py::arg("dims"), py::arg("min"), py::arg("max"));
  py::class_<SphereShape, Shape, std::shared_ptr<SphereShape>>(m, "SphereShape")
      .def(py::init<int, const Vec3&, double>(), py::arg("dims"), py::arg("center"), py::arg("radius"));
  py::class_<CylinderShape, Shape, std::shared_ptr<CylinderShape>>(m, "CylinderShape")
      .def(py::init<double, double, double, double, double>(), py::arg("cx"), py::arg("cy"), py::arg("radius"),
           py::arg("z_min"), py::arg("z_max"));
  py::class_<ImageShape, Shape, std::shared_ptr<ImageShape>>(m, "ImageShape")
      .def(py::init([](int dims, py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast> occ, double x0,
                       double x1, double y0, double y1, double z0, double z1, double yaw) {
             if (occ.ndim() != 2 && occ.ndim() != 3)
               throw std::invalid_argument("occupancy must be a 2-D (rows, cols) or 3-D (layers, rows, cols) array");
             std::vector<std::uint8_t> data(occ.data(), occ.data() + occ.size());
             const py::ssize_t layers = occ.ndim() == 3 ? occ.shape(0) : 1;
             const int a = occ.ndim() == 3 ? 1 : 0;
             return std::make_shared<ImageShape>(dims, layers, occ.shape(a), occ.shape(a + 1), std::move(data), x0, x1,
                                                 y0, y1, z0, z1, yaw);
           }),
           py::arg("dims"), py::arg("occupied"), py::arg("x_min"), py::arg("x_max"), py::arg("y_min"), py::arg("y_max"),
           py::arg("z_min") = 0.0, py::arg("z_max") = 0.0, py::kw_only(), py::arg("yaw") = 0.0,
           "An occupancy map: occupied[row, col] (row 0 at y = y_max; in 3-D extruded between z_min and z_max) or "
           "occupied[layer, row, col] (3-D; layer 0 at z = z_min). yaw (one layer): the map turned counterclockwise "
           "about (x_min, y_min), as a ROS map's origin yaw; the extent is the map's own, before the turn.");

  m.def(
      "read_octomap",
      [](const std::string& path, std::int64_t max_voxels) {
        VoxelMap map;
        {
          py::gil_scoped_release release;
          map = read_octomap(path, max_voxels);
        }
        py::array_t<std::uint8_t> state(std::vector<py::ssize_t>{map.layers, map.rows, map.cols});
        std::copy(map.state.begin(), map.state.end(), state.mutable_data());
        py::dict out;
        out["resolution"] = map.resolution;
        out["lower"] = std::vector<double>(map.lower.begin(), map.lower.end());
        out["upper"] = std::vector<double>(map.upper.begin(), map.upper.end());
        out["state"] = state;
        out["occupied_leaves"] = map.occupied_leaves;
        out["free_leaves"] = map.free_leaves;
        return out;
      },
      py::arg("path"), py::arg("max_voxels") = 100000000,
      "An OctoMap .bt file as a dense voxel map at the tree's resolution: a dict of resolution, lower, upper "
      "(the bounding box of its known leaves), state[layer, row, col] (0 free, 1 occupied, 2 unknown; row 0 at y = "
      "upper, layer 0 at z = lower), occupied_leaves, free_leaves.");

  m.def(
      "signed_distances",
      [](const std::vector<std::shared_ptr<Shape>>& shapes, PointArray pts) {
        if (pts.ndim() != 2 || pts.shape(1) < 2 || pts.shape(1) > 3)
          throw std::invalid_argument("points must be N x 2 or N x 3");
        ShapeList list(shapes.begin(), shapes.end());
        const auto n = pts.shape(0), d = pts.shape(1);
        py::array_t<double> out(n);
        auto o = out.mutable_unchecked<1>();
        auto p = pts.unchecked<2>();
        {
          py::gil_scoped_release release;
          for (py::ssize_t i = 0; i < n; ++i) o(i) = signed_distance(list, {p(i, 0), p(i, 1), d == 3 ? p(i, 2) : 0.0});
        }
        return out;
      },
      py::arg("shapes"), py::arg("points"),
      "Smallest signed distance to the shapes at each point (+inf without shapes).");
  m.def(
      "mark_nodes",
      [](const Grid& g, const std::vector<std::shared_ptr<Shape>>& shapes, double inflation) {
        ShapeList list(shapes.begin(), shapes.end());
        std::vector<std::uint8_t> mask;
        {
          py::gil_scoped_release release;
          mask = mark_nodes(g, list, inflation);
        }
        py::array_t<std::uint8_t> out(static_cast<py::ssize_t>(mask.size()));
        std::copy(mask.begin(), mask.end(), out.mutable_data());
        return out;
      },
      py::arg("grid"), py::arg("shapes"), py::arg("inflation"),
      "1 at every node within `inflation` of a shape (the planner's obstacle marking), flat in the grid's order.");
}

}  // namespace hpfvva_py
