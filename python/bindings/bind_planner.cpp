#include "hpfvva/planner.hpp"
#include "pybind.hpp"

namespace hpfvva_py {
using namespace hpfvva;

namespace {
std::vector<py::ssize_t> grid_shape(const Grid& g) {
  if (g.dims == 2) return {static_cast<py::ssize_t>(g.shape[0]), static_cast<py::ssize_t>(g.shape[1])};
  return {static_cast<py::ssize_t>(g.shape[0]), static_cast<py::ssize_t>(g.shape[1]),
          static_cast<py::ssize_t>(g.shape[2])};
}

template <class T>
py::array_t<T> as_grid_array(const Grid& g, const std::vector<T>& v) {
  py::array_t<T> out(grid_shape(g));
  std::copy(v.begin(), v.end(), out.mutable_data());
  return out;
}

py::array_t<double> points_array(const std::vector<Vec3>& pts, int dims) {
  py::array_t<double> out({static_cast<py::ssize_t>(pts.size()), static_cast<py::ssize_t>(dims)});
  auto o = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < pts.size(); ++i)
    for (int k = 0; k < dims; ++k) o(i, k) = pts[i][k];
  return out;
}

std::vector<std::uint8_t> flat_mask(const Grid& g,
                                    py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast> a) {
  if (a.size() != g.size()) throw std::invalid_argument("mask must have one entry per grid node");
  return {a.data(), a.data() + a.size()};
}
}  // namespace

void bind_planner(py::module_& m) {
  py::class_<PathSettings>(m, "PathSettings")
      .def(py::init<>())
      .def_readwrite("rtol", &PathSettings::rtol)
      .def_readwrite("atol", &PathSettings::atol)
      .def_readwrite("output_spacing", &PathSettings::output_spacing)
      .def_readwrite("max_length", &PathSettings::max_length)
      .def_readwrite("max_steps", &PathSettings::max_steps);

  py::class_<DirectionalRegion>(m, "DirectionalRegion")
      .def(py::init([](std::shared_ptr<Shape> shape, const Vec3& direction) {
             return DirectionalRegion{shape, direction};
           }),
           py::arg("shape"), py::arg("direction"))
      .def_property_readonly("shape",
                             [](const DirectionalRegion& r) { return std::const_pointer_cast<Shape>(r.shape); })
      .def_readonly("direction", &DirectionalRegion::direction);

  py::class_<PlannerSettings>(m, "PlannerSettings")
      .def(py::init<>())
      .def_readwrite("grid", &PlannerSettings::grid)
      .def_readwrite("open_boundary", &PlannerSettings::open_boundary)
      .def_property(
          "obstacles",
          [](const PlannerSettings& s) {
            std::vector<std::shared_ptr<Shape>> out;
            for (const auto& p : s.obstacles) out.push_back(std::const_pointer_cast<Shape>(p));
            return out;
          },
          [](PlannerSettings& s, const std::vector<std::shared_ptr<Shape>>& v) {
            s.obstacles.assign(v.begin(), v.end());
          })
      .def_readwrite("start", &PlannerSettings::start)
      .def_readwrite("goal", &PlannerSettings::goal)
      .def_readwrite("goal_radius", &PlannerSettings::goal_radius)
      .def_readwrite("formulation", &PlannerSettings::formulation)
      .def_readwrite("margin", &PlannerSettings::margin)
      .def_readwrite("flat_tolerance", &PlannerSettings::flat_tolerance)
      .def_readwrite("compute_path", &PlannerSettings::compute_path)
      .def_readwrite("path", &PlannerSettings::path)
      .def_readwrite("regions", &PlannerSettings::regions)
      .def_readwrite("sigma_forward", &PlannerSettings::sigma_forward)
      .def_readwrite("sigma_backward", &PlannerSettings::sigma_backward)
      .def_readwrite("max_directional_iterations", &PlannerSettings::max_directional_iterations)
      .def_readwrite("fitness", &PlannerSettings::fitness)
      .def_readwrite("start_radius", &PlannerSettings::start_radius)
      .def_property(
          "forbidden",
          [](const PlannerSettings& s) {
            std::vector<std::shared_ptr<Shape>> out;
            for (const auto& p : s.forbidden) out.push_back(std::const_pointer_cast<Shape>(p));
            return out;
          },
          [](PlannerSettings& s, const std::vector<std::shared_ptr<Shape>>& v) {
            s.forbidden.assign(v.begin(), v.end());
          });

  py::class_<HarmonicField, std::shared_ptr<HarmonicField>>(m, "HarmonicField")
      .def_property_readonly("grid", &HarmonicField::grid)
      .def_property_readonly("open_boundary", &HarmonicField::open_boundary)
      .def(
          "potential", [](const HarmonicField& f) { return as_grid_array(f.grid(), f.potential()); },
          "V = 1 - W at every node, in the paper's convention (index order x, y[, z]).")
      .def(
          "log_attraction", [](const HarmonicField& f) { return as_grid_array(f.grid(), f.log_attraction()); },
          "ln(1 - V) at every node; -inf where 1 - V = 0.")
      .def(
          "kind", [](const HarmonicField& f) { return as_grid_array(f.grid(), f.kind()); },
          "Node kind: 0 free, 1 obstacle, 2 goal, 3 free but not connected to the goal.")
      .def(
          "directions",
          [](const HarmonicField& f, py::array_t<double, py::array::c_style | py::array::forcecast> pts) {
            const int d = f.grid().dims;
            if (pts.ndim() != 2 || pts.shape(1) != d) throw std::invalid_argument("points must be an N x dims array");
            const auto n = pts.shape(0);
            py::array_t<double> out({n, static_cast<py::ssize_t>(d)});
            py::array_t<bool> ok(n);
            auto p = pts.unchecked<2>();
            auto o = out.mutable_unchecked<2>();
            auto v = ok.mutable_unchecked<1>();
            {
              py::gil_scoped_release release;
              for (py::ssize_t i = 0; i < n; ++i) {
                Vec3 q{p(i, 0), p(i, 1), d == 3 ? p(i, 2) : 0.0}, dir;
                v(i) = f.direction(q, dir);
                for (int k = 0; k < d; ++k) o(i, k) = dir[k];
              }
            }
            return py::make_tuple(out, ok);
          },
          py::arg("points"), "Unit vectors of -grad V at N points (N x dims) and whether each is defined.")
      .def(
          "gradients",
          [](const HarmonicField& f, py::array_t<double, py::array::c_style | py::array::forcecast> pts) {
            const int d = f.grid().dims;
            if (pts.ndim() != 2 || pts.shape(1) != d) throw std::invalid_argument("points must be an N x dims array");
            const auto n = pts.shape(0);
            py::array_t<double> val(n), grad({n, static_cast<py::ssize_t>(d)});
            py::array_t<std::int64_t> ex(n);
            auto p = pts.unchecked<2>();
            auto vv = val.mutable_unchecked<1>();
            auto gg = grad.mutable_unchecked<2>();
            auto ee = ex.mutable_unchecked<1>();
            for (py::ssize_t i = 0; i < n; ++i) {
              const auto s = f.sample({p(i, 0), p(i, 1), d == 3 ? p(i, 2) : 0.0});
              vv(i) = s.value;
              ee(i) = s.exponent;
              for (int k = 0; k < d; ++k) gg(i, k) = s.gradient[k];
            }
            return py::make_tuple(val, grad, ex);
          },
          py::arg("points"), "Interpolated W = 1 - V and grad W at N points, each scaled by 2**(-256 * exponent[i]).");

  py::class_<KinematicPath>(m, "KinematicPath")
      .def_readonly("s", &KinematicPath::s)
      .def_readonly("status", &KinematicPath::status)
      .def_readonly("message", &KinematicPath::message)
      .def_readonly("length", &KinematicPath::length)
      .def_readonly("min_clearance", &KinematicPath::min_clearance)
      .def_readonly("min_boundary_clearance", &KinematicPath::min_boundary_clearance)
      .def_readonly("steps", &KinematicPath::steps)
      .def_readonly("rhs_evals", &KinematicPath::rhs_evals);

  py::class_<PlanResult>(m, "PlanResult")
      .def_property_readonly("field",
                             [](const PlanResult& r) { return std::const_pointer_cast<HarmonicField>(r.field); })
      .def_readonly("path", &PlanResult::path)
      .def_property_readonly("points",
                             [](const PlanResult& r) { return points_array(r.path.points, r.field->grid().dims); })
      .def_readonly("status", &PlanResult::status)
      .def_readonly("message", &PlanResult::message)
      .def_readonly("start_connected", &PlanResult::start_connected)
      .def_readonly("cells", &PlanResult::cells)
      .def_readonly("free_cells", &PlanResult::free_cells)
      .def_readonly("reachable_cells", &PlanResult::reachable_cells)
      .def_readonly("goal_cells", &PlanResult::goal_cells)
      .def_readonly("unknowns", &PlanResult::unknowns)
      .def_readonly("flat_cells", &PlanResult::flat_cells)
      .def_readonly("levels", &PlanResult::levels)
      .def_readonly("directional_status", &PlanResult::directional_status)
      .def_readonly("directional_iterations", &PlanResult::directional_iterations)
      .def_readonly("directional_nodes", &PlanResult::directional_nodes)
      .def_readonly("directional_changed", &PlanResult::directional_changed)
      .def_readonly("directional_backward", &PlanResult::directional_backward)
      .def_readonly("directional_period", &PlanResult::directional_period)
      .def_readonly("directional_change", &PlanResult::directional_change)
      .def_readonly("deep_unknowns", &PlanResult::deep_unknowns)
      .def_readonly("margin", &PlanResult::margin)
      .def_readonly("goal_radius", &PlanResult::goal_radius)
      .def_readonly("factor_nonzeros", &PlanResult::factor_nonzeros)
      .def_readonly("ordering", &PlanResult::ordering)
      .def_readonly("assemble_seconds", &PlanResult::assemble_seconds)
      .def_readonly("factor_seconds", &PlanResult::factor_seconds)
      .def_readonly("triangular_seconds", &PlanResult::triangular_seconds)
      .def_readonly("solve_seconds", &PlanResult::solve_seconds)
      .def_readonly("path_seconds", &PlanResult::path_seconds);

  m.def(
      "plan",
      [](const PlannerSettings& s) {
        py::gil_scoped_release release;
        return plan(s);
      },
      py::arg("settings"), "Solve the harmonic potential of eq. (1) and trace the kinematic path of eq. (2).");
  m.def("default_margin", &default_margin, py::arg("grid"));
  py::class_<Replanner>(m, "Replanner")
      .def(py::init<const PlannerSettings&>(), py::arg("settings"))
      .def(
          "replan",
          [](Replanner& r, const std::vector<Vec3>& centers, const std::vector<double>& radii) {
            if (centers.size() != radii.size()) throw std::invalid_argument("one radius per centre");
            std::shared_ptr<const HarmonicField> f;
            {
              py::gil_scoped_release release;
              f = r.replan(centers, radii);
            }
            return std::const_pointer_cast<HarmonicField>(f);
          },
          py::arg("centers"), py::arg("radii"), "The field with these spheres as obstacles (refactorization only).")
      .def_property_readonly("replans", &Replanner::replans)
      .def_property_readonly("analyses", &Replanner::analyses)
      .def_property_readonly("last_flat_cells", &Replanner::last_flat_cells)
      .def_property_readonly("seconds", &Replanner::seconds);

  m.def(
      "assemble_laplacian",
      [](const Grid& g, py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast> dirichlet, bool open) {
        LaplacianSystem s = LaplacianSystem::assemble(g, flat_mask(g, dirichlet), open);
        return py::make_tuple(py::array(py::cast(s.matrix.colptr)), py::array(py::cast(s.matrix.rowind)),
                              py::array(py::cast(s.matrix.values)), py::array(py::cast(s.node_of_unknown)));
      },
      py::arg("grid"), py::arg("dirichlet"), py::arg("open_boundary") = false,
      "Upper triangle (CSC: colptr, rowind, values) of the stencil matrix over the non-Dirichlet nodes, and their node "
      "ids.");
  m.def(
      "solve_laplacian",
      [](const Grid& g, py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast> dirichlet,
         py::array_t<double, py::array::c_style | py::array::forcecast> values, bool open, bool extended) {
        if (values.size() != g.size()) throw std::invalid_argument("values must have one entry per grid node");
        std::vector<double> v(values.data(), values.data() + values.size());
        std::vector<std::uint8_t> mask = flat_mask(g, dirichlet);
        std::vector<double> out;
        {
          py::gil_scoped_release release;
          HarmonicSolver solver(LaplacianSystem::assemble(g, mask, open));
          if (extended) {
            const auto x = solver.solve_extended(v);
            out.resize(x.size());
            for (std::size_t i = 0; i < x.size(); ++i)
              out[i] = x[i].m == 0.0 ? -std::numeric_limits<double>::infinity() : x[i].log();
          } else {
            out = solver.solve(v);
          }
        }
        return as_grid_array(g, out);
      },
      py::arg("grid"), py::arg("dirichlet"), py::arg("values"), py::arg("open_boundary") = false,
      py::arg("extended") = false,
      "Solve the discrete Laplace equation with Dirichlet values at the masked nodes; extended=True returns ln of the "
      "solution.");
}

}  // namespace hpfvva_py
