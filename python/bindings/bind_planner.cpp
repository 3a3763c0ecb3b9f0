#include <cmath>
#include <limits>
#include <optional>

#include "hpfvva/planner/multigrid.hpp"
#include "hpfvva/planner/planner.hpp"
#include "hpfvva/planner/potential.hpp"
#include "hpfvva/planner/replanner.hpp"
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

void check_points(const PointArray& pts, int dims) {
  if (pts.ndim() != 2 || pts.shape(1) != dims) throw std::invalid_argument("points must be an N x dims array");
}

template <class S>
py::class_<S> shapes_property(py::class_<S> cls, const char* name, ShapeList S::*member) {
  return cls.def_property(
      name,
      [member](const S& s) {
        std::vector<std::shared_ptr<Shape>> out;
        for (const auto& p : s.*member) out.push_back(std::const_pointer_cast<Shape>(p));
        return out;
      },
      [member](S& s, const std::vector<std::shared_ptr<Shape>>& v) { (s.*member).assign(v.begin(), v.end()); });
}
}  // namespace

// Enums and the settings structs (defaults: the C++ constructors).
void bind_settings(py::module_& m) {
  py::enum_<ProblemType>(m, "ProblemType", "Eq. (1) harmonic, eq. (3) directional, eq. (4) weighted, the drift planner")
      .value("harmonic", ProblemType::harmonic)
      .value("directional", ProblemType::directional)
      .value("weighted", ProblemType::weighted)
      .value("drift", ProblemType::drift);
  py::enum_<Formulation>(m, "Formulation").value("scaled", Formulation::scaled).value("direct", Formulation::direct);
  py::enum_<SolverMethod>(m, "SolverMethod")
      .value("automatic", SolverMethod::automatic)
      .value("direct", SolverMethod::direct)
      .value("multigrid", SolverMethod::multigrid);
  py::enum_<PlanStatus>(m, "PlanStatus")
      .value("reached", PlanStatus::reached)
      .value("not_reached", PlanStatus::not_reached);
  py::enum_<PathStatus>(m, "PathStatus")
      .value("reached", PathStatus::reached)
      .value("stalled", PathStatus::stalled)
      .value("collided", PathStatus::collided)
      .value("left_world", PathStatus::left_world)
      .value("length_limit", PathStatus::length_limit)
      .value("failed", PathStatus::failed)
      .value("unreachable", PathStatus::unreachable);
  py::enum_<DirectionalStatus>(m, "DirectionalStatus")
      .value("none", DirectionalStatus::none)
      .value("settled", DirectionalStatus::settled)
      .value("cycle", DirectionalStatus::cycle)
      .value("not_settled", DirectionalStatus::not_settled);
  py::enum_<NodeKind>(m, "NodeKind", "Node kinds of HarmonicField.kind()")
      .value("free", kFree)
      .value("obstacle", kObstacle)
      .value("goal", kGoal)
      .value("unreached", kUnreached)
      .value("excluded", kExcluded)
      .value("start", kStart);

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

  py::class_<PlannerSettings> settings(m, "PlannerSettings", "Defaults are the C++ constructor's.");
  settings.def(py::init<>())
      .def("__copy__", [](const PlannerSettings& s) { return PlannerSettings(s); })
      .def_readwrite("grid", &PlannerSettings::grid)
      .def_readwrite("open_boundary", &PlannerSettings::open_boundary)
      .def_readwrite("start", &PlannerSettings::start)
      .def_readwrite("goal", &PlannerSettings::goal)
      .def_readwrite("goal_radius", &PlannerSettings::goal_radius)
      .def_readwrite("method", &PlannerSettings::method)
      .def_readwrite("sensed", &PlannerSettings::sensed)
      .def_readwrite("tolerance", &PlannerSettings::tolerance)
      .def_readwrite("max_iterations", &PlannerSettings::max_iterations)
      .def_readwrite("certify", &PlannerSettings::certify)
      .def_readwrite("certify_always", &PlannerSettings::certify_always)
      .def_readwrite("certified_accuracy", &PlannerSettings::certified_accuracy)
      .def_readwrite("certificate_tolerance", &PlannerSettings::certificate_tolerance)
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
      .def_readwrite("drift", &PlannerSettings::drift)
      .def_readwrite("drift_wind", &PlannerSettings::drift_wind)
      .def_readwrite("drift_gain", &PlannerSettings::drift_gain)
      .def_readwrite("drift_speed", &PlannerSettings::drift_speed)
      .def_readwrite("max_drift_iterations", &PlannerSettings::max_drift_iterations)
      .def_readwrite("drift_tolerance", &PlannerSettings::drift_tolerance);
  shapes_property(settings, "obstacles", &PlannerSettings::obstacles);
  shapes_property(settings, "forbidden", &PlannerSettings::forbidden);
}

// The solved field, sampled with one core call per array of points.
void bind_field(py::module_& m) {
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
          "NodeKind per node (uint8).")
      .def(
          "directions",
          [](const HarmonicField& f, PointArray pts) {
            const int d = f.grid().dims;
            check_points(pts, d);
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
          "log_attractions",
          [](const HarmonicField& f, PointArray pts) {
            const int d = f.grid().dims;
            check_points(pts, d);
            const auto n = pts.shape(0);
            py::array_t<double> out(n);
            auto p = pts.unchecked<2>();
            auto o = out.mutable_unchecked<1>();
            {
              py::gil_scoped_release release;
              for (py::ssize_t i = 0; i < n; ++i) {
                const auto s = f.sample({p(i, 0), p(i, 1), d == 3 ? p(i, 2) : 0.0});
                o(i) = s.value > 0.0
                           ? std::log(s.value) + static_cast<double>(XFloat::kShift * s.exponent) * std::log(2.0)
                           : -std::numeric_limits<double>::infinity();
              }
            }
            return out;
          },
          py::arg("points"), "Interpolated ln W = ln(1 - V) at N points (-inf where W = 0).")
      .def(py::pickle(
          // Every member, so that a field solved once ships to sweep workers (processes, Dask) whole: the grid,
          // W as extended-exponent mantissas and exponents, node kinds, the start region and conductivities.
          [](const HarmonicField& f) {
            const Grid& g = f.grid();
            const auto n = static_cast<py::ssize_t>(f.attraction().size());
            py::array_t<double> mant(n);
            py::array_t<std::int64_t> expo(n);
            for (py::ssize_t i = 0; i < n; ++i) {
              mant.mutable_at(i) = f.attraction()[i].m;
              expo.mutable_at(i) = f.attraction()[i].e;
            }
            py::array_t<std::uint8_t> kind(n, f.kind().data());
            py::array_t<double> sigma(static_cast<py::ssize_t>(f.conductivity().size()), f.conductivity().data());
            return py::make_tuple(g.dims, g.lower, g.upper, g.spacing, mant, expo, kind, f.open_boundary(),
                                  f.has_start_region(), f.start_center(), f.start_radius(), f.start_exit(), sigma);
          },
          [](const py::tuple& t) {
            if (t.size() != 13) throw std::runtime_error("HarmonicField.__setstate__: not a pickled HarmonicField");
            const Grid g = Grid::from_box(t[0].cast<int>(), t[1].cast<Vec3>(), t[2].cast<Vec3>(), t[3].cast<double>());
            const auto mant = t[4].cast<py::array_t<double, py::array::c_style | py::array::forcecast>>();
            const auto expo = t[5].cast<py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>>();
            const auto kind = t[6].cast<py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>>();
            const auto sig = t[12].cast<py::array_t<double, py::array::c_style | py::array::forcecast>>();
            if (mant.size() != expo.size() || mant.size() != kind.size())
              throw std::runtime_error("HarmonicField.__setstate__: arrays of different lengths");
            std::vector<XFloat> w(static_cast<std::size_t>(mant.size()));
            for (std::size_t i = 0; i < w.size(); ++i) w[i] = XFloat{mant.data()[i], expo.data()[i]};
            auto f = std::make_shared<HarmonicField>(
                g, std::move(w), std::vector<std::uint8_t>(kind.data(), kind.data() + kind.size()), t[7].cast<bool>());
            if (t[8].cast<bool>()) f->set_start_region(t[9].cast<Vec3>(), t[10].cast<double>(), t[11].cast<Vec3>());
            if (sig.size() > 0) f->set_conductivity(std::vector<double>(sig.data(), sig.data() + sig.size()));
            return f;
          }))
      .def("__repr__", [](const HarmonicField& f) {
        const Grid& g = f.grid();
        std::string s = "<HarmonicField " + std::to_string(g.shape[0]) + " x " + std::to_string(g.shape[1]);
        if (g.dims == 3) s += " x " + std::to_string(g.shape[2]);
        return s + (f.open_boundary() ? ", open boundary>" : ">");
      });
}

// The plan's results: the path of eq. (2) and the nested reports.
void bind_plan_result(py::module_& m) {
  py::class_<KinematicPath>(m, "KinematicPath")
      .def_readonly("s", &KinematicPath::s)
      .def_readonly("status", &KinematicPath::status)
      .def_readonly("message", &KinematicPath::message)
      .def_readonly("length", &KinematicPath::length)
      .def_readonly("min_clearance", &KinematicPath::min_clearance)
      .def_readonly("min_boundary_clearance", &KinematicPath::min_boundary_clearance)
      .def_readonly("steps", &KinematicPath::steps)
      .def_readonly("rhs_evals", &KinematicPath::rhs_evals)
      .def_property_readonly(
          "points", [](const KinematicPath& p) { return points_array(p.points, 3); },
          "The stored points (N x 3; z is 0 on a 2-D world).");

  py::class_<NodeCounts>(m, "NodeCounts")
      .def_readonly("cells", &NodeCounts::cells)
      .def_readonly("free_cells", &NodeCounts::free_cells)
      .def_readonly("reachable_cells", &NodeCounts::reachable_cells)
      .def_readonly("goal_cells", &NodeCounts::goal_cells)
      .def_readonly("unknowns", &NodeCounts::unknowns)
      .def_readonly("flat_cells", &NodeCounts::flat_cells);
  py::class_<SolverReport>(m, "SolverReport")
      .def_readonly("method", &SolverReport::method)
      .def_readonly("iterations", &SolverReport::iterations)
      .def_readonly("relative_residual", &SolverReport::relative_residual)
      .def_readonly("ranks", &SolverReport::ranks)
      .def_readonly("classification_ranks", &SolverReport::classification_ranks)
      .def_readonly("levels", &SolverReport::levels)
      .def_readonly("deep_unknowns", &SolverReport::deep_unknowns)
      .def_readonly("deep_multigrid_levels", &SolverReport::deep_multigrid_levels)
      .def_readonly("certified", &SolverReport::certified)
      .def_readonly("certificate_iterations", &SolverReport::certificate_iterations)
      .def_readonly("factor_nonzeros", &SolverReport::factor_nonzeros)
      .def_readonly("ordering", &SolverReport::ordering);
  py::class_<DriftReport>(m, "DriftReport")
      .def_readonly("status", &DriftReport::status)
      .def_readonly("iterations", &DriftReport::iterations)
      .def_readonly("change", &DriftReport::change)
      .def_readonly("sigma_min", &DriftReport::sigma_min)
      .def_readonly("sigma_max", &DriftReport::sigma_max);
  py::class_<DirectionalReport>(m, "DirectionalReport")
      .def_readonly("status", &DirectionalReport::status)
      .def_readonly("iterations", &DirectionalReport::iterations)
      .def_readonly("nodes", &DirectionalReport::nodes)
      .def_readonly("changed", &DirectionalReport::changed)
      .def_readonly("backward", &DirectionalReport::backward)
      .def_readonly("period", &DirectionalReport::period)
      .def_readonly("change", &DirectionalReport::change)
      .def_readonly("changed_lower", &DirectionalReport::changed_lower)
      .def_readonly("changed_upper", &DirectionalReport::changed_upper);
  py::class_<PlanTimings>(m, "PlanTimings")
      .def_readonly("assemble", &PlanTimings::assemble)
      .def_readonly("factor", &PlanTimings::factor)
      .def_readonly("triangular", &PlanTimings::triangular)
      .def_readonly("solve", &PlanTimings::solve)
      .def_readonly("path", &PlanTimings::path);
  py::class_<PlanResult>(m, "PlanResult")
      .def_property_readonly("field",
                             [](const PlanResult& r) { return std::const_pointer_cast<HarmonicField>(r.field); })
      .def_readonly("path", &PlanResult::path)
      .def_property_readonly("points",
                             [](const PlanResult& r) { return points_array(r.path.points, r.field->grid().dims); })
      .def_readonly("status", &PlanResult::status)
      .def_readonly("message", &PlanResult::message)
      .def_readonly("problem", &PlanResult::problem)
      .def_readonly("start_connected", &PlanResult::start_connected)
      .def_readonly("margin", &PlanResult::margin)
      .def_readonly("goal_radius", &PlanResult::goal_radius)
      .def_readonly("start_radius", &PlanResult::start_radius)
      .def_readonly("nodes", &PlanResult::nodes)
      .def_readonly("solver", &PlanResult::solver)
      .def_readonly("directional", &PlanResult::directional)
      .def_readonly("drift", &PlanResult::drift)
      .def_readonly("timings", &PlanResult::timings)
      .def("__repr__", [](const PlanResult& r) {
        return std::string("<PlanResult ") + to_string(r.problem) + " " + to_string(r.status) + ", " +
               std::to_string(r.nodes.cells) + " cells, " + std::to_string(r.nodes.flat_cells) + " flat>";
      });
}

// The planner, the replanner and direct use of the stencil and solver.
void bind_plan_functions(py::module_& m) {
  m.def(
      "polyline_distances",
      [](PointArray points, PointArray path) {
        if (points.ndim() != 2 || path.ndim() != 2 || points.shape(1) != path.shape(1) || points.shape(1) < 2 ||
            points.shape(1) > 3)
          throw std::invalid_argument("points and path must be N x d and M x d arrays, d = 2 or 3");
        const int d = static_cast<int>(points.shape(1));
        auto to_vec = [d](const PointArray& a) {
          std::vector<Vec3> v(static_cast<std::size_t>(a.shape(0)), Vec3{0.0, 0.0, 0.0});
          auto u = a.unchecked<2>();
          for (py::ssize_t i = 0; i < a.shape(0); ++i)
            for (int k = 0; k < d; ++k) v[i][k] = u(i, k);
          return v;
        };
        const std::vector<Vec3> p = to_vec(points), q = to_vec(path);
        std::vector<double> out;
        {
          py::gil_scoped_release release;
          out = polyline_distances(p, q, d);
        }
        return py::array(py::cast(out));
      },
      py::arg("points"), py::arg("path"),
      "Distance from each point (N x d) to the polyline through path (M x d): proposition 3's deviation.");
  m.def(
      "plan",
      [](const PlannerSettings& s) {
        py::gil_scoped_release release;
        return plan(s);
      },
      py::arg("settings"), "Solve eq. (1), (3) or (4) and trace the kinematic path of eq. (2).");
  m.def(
      "path_from",
      [](const PlannerSettings& s, const PlanResult& planned, const Vec3& start) {
        py::gil_scoped_release release;
        return path_from(s, planned, start);
      },
      py::arg("settings"), py::arg("plan"), py::arg("start"),
      "The kinematic path of eq. (2) on a solved plan's field from another start (unreachable at once when the "
      "start's cell is cut off from the goal).");
  m.def(
      "integrate_path",
      [](std::shared_ptr<HarmonicField> field, const std::vector<std::shared_ptr<Shape>>& obstacles, const Vec3& start,
         const Vec3& goal, double goal_radius, const PathSettings& settings) {
        ShapeList list(obstacles.begin(), obstacles.end());
        py::gil_scoped_release release;
        return integrate_path(*field, list, start, goal, goal_radius, settings);
      },
      py::arg("field"), py::arg("obstacles"), py::arg("start"), py::arg("goal"), py::arg("goal_radius"),
      py::arg("settings"), "The kinematic path of eq. (2) on a field (a replanned one, for instance).");
  m.def("default_margin", &default_margin, py::arg("grid"));
  py::class_<Replanner>(m, "Replanner")
      .def(py::init([](const PlannerSettings& s) {
             py::gil_scoped_release release;
             return std::make_unique<Replanner>(s);
           }),
           py::arg("settings"))
      .def(
          "replan",
          [](Replanner& r, const std::vector<Vec3>& centers, const std::vector<double>& radii,
             std::optional<py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>> blocked) {
            if (centers.size() != radii.size()) throw std::invalid_argument("one radius per centre");
            std::vector<std::uint8_t> mask;
            if (blocked) mask.assign(blocked->data(), blocked->data() + blocked->size());
            std::shared_ptr<const HarmonicField> f;
            {
              py::gil_scoped_release release;
              f = r.replan(centers, radii, mask);
            }
            return std::const_pointer_cast<HarmonicField>(f);
          },
          py::arg("centers"), py::arg("radii"), py::arg("blocked") = py::none(),
          "The field with these spheres, and the nodes flagged in `blocked` (one per node), as obstacles (direct: "
          "a refactorization; multigrid: a warm-started solve).")
      .def_property_readonly("replans", &Replanner::replans)
      .def_property_readonly("analyses", &Replanner::analyses)
      .def_property_readonly("ranks", &Replanner::ranks, "MPI ranks the replans are split over (mpiexec -n N)")
      .def_property_readonly("last_flat_cells", &Replanner::last_flat_cells)
      .def_property_readonly("seconds", &Replanner::seconds)
      .def_property_readonly("goal_radius", &Replanner::goal_radius)
      .def_property_readonly("method", &Replanner::method)
      .def_property_readonly("iterations", &Replanner::iterations)
      .def_property_readonly("initial_plan", &Replanner::initial_plan, py::return_value_policy::copy);
  m.def("chooses_multigrid", &chooses_multigrid, py::arg("method"), py::arg("formulation"), py::arg("dims"),
        py::arg("unknowns"), py::arg("sensed") = false,
        "Whether plan() solves a problem of this many unknowns by multigrid (sensed: replanned on what a sensor "
        "sees).");
  m.attr("MULTIGRID_UNKNOWNS_3D") = kMultigridUnknowns3d;
  m.attr("MULTIGRID_UNKNOWNS_2D") = kMultigridUnknowns2d;
  m.def(
      "mpi_world",
      [] {
        const MpiWorld w = mpi_world();
        return py::make_tuple(w.rank, w.size);
      },
      "(rank, size) of MPI_COMM_WORLD, starting MPI in this thread if it is not running: under mpiexec -n N the "
      "multigrid solves are split over the N ranks.");
  m.def(
      "mpi_first_refusal",
      [](bool refused, const std::string& message) {
        MpiRefusal r;
        {
          py::gil_scoped_release release;
          r = mpi_first_refusal(refused, message);
        }
        return py::make_tuple(r.rank, r.message);
      },
      py::arg("refused"), py::arg("message") = "",
      "Collective over MPI_COMM_WORLD (every rank calls it, before a collective solve): (rank, message) of the lowest "
      "rank that refused, or (-1, '') when none did.");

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

namespace {
// The multigrid solver alone: HYPRE's PFMG-preconditioned CG on the planner's stencil, without the node
// classification, the extended range or the deep remainders of plan() (for benchmarks, and checks against
// other solvers on the same matrix). It keeps its grid, to shape what it returns.
struct BoundMultigrid {
  Grid grid;
  std::unique_ptr<MultigridSolver> solver;
  MultigridReport report;
};

void bind_multigrid(py::module_& m) {
  py::class_<BoundMultigrid>(m, "MultigridSolver",
                             "HYPRE's PFMG-preconditioned CG on the planner's stencil over one grid (planner/"
                             "multigrid.hpp); under mpiexec -n N its calls are collective over the N ranks.")
      .def(py::init([](const Grid& g, double tolerance, int max_iterations) {
             auto b = std::make_unique<BoundMultigrid>();
             b->grid = g;
             py::gil_scoped_release release;
             b->solver = std::make_unique<MultigridSolver>(g, tolerance, max_iterations);
             return b;
           }),
           py::arg("grid"), py::arg("tolerance") = 1e-10, py::arg("max_iterations") = 500)
      .def(
          "set_operator",
          [](BoundMultigrid& b, py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast> dirichlet,
             bool open) {
            std::vector<std::uint8_t> mask = flat_mask(b.grid, dirichlet);
            py::gil_scoped_release release;
            b.solver->set_operator(mask, open, {});
          },
          py::arg("dirichlet"), py::arg("open_boundary") = false,
          "The Laplacian with identity rows at the nodes flagged in `dirichlet` (one per node), and its multigrid "
          "set-up.")
      .def(
          "solve",
          [](BoundMultigrid& b, py::array_t<double, py::array::c_style | py::array::forcecast> values) {
            if (values.size() != b.grid.size()) throw std::invalid_argument("values must have one entry per grid node");
            std::vector<double> v(values.data(), values.data() + values.size()), x;
            {
              py::gil_scoped_release release;
              x = b.solver->solve(v, b.report);
            }
            return as_grid_array(b.grid, x);
          },
          py::arg("values"),
          "The solution with the Dirichlet nodes at `values` (one per node), from zero; RuntimeError when CG does "
          "not reach the tolerance.")
      .def(
          "solve_source",
          [](BoundMultigrid& b, py::array_t<double, py::array::c_style | py::array::forcecast> source,
             double tolerance) {
            if (source.size() != b.grid.size()) throw std::invalid_argument("source must have one entry per grid node");
            std::vector<double> f(source.data(), source.data() + source.size()), y;
            {
              py::gil_scoped_release release;
              y = b.solver->solve_source(f, tolerance, b.report);
            }
            return as_grid_array(b.grid, y);
          },
          py::arg("source"), py::arg("tolerance"),
          "y with (A y) = source at the free nodes and 0 at the Dirichlet nodes, by CG from zero on the same "
          "hierarchy, to `tolerance` or the iteration limit (never raises for a CG that stopped short: see "
          "converged).")
      .def(
          "apply",
          [](BoundMultigrid& b, py::array_t<double, py::array::c_style | py::array::forcecast> v) {
            if (v.size() != b.grid.size()) throw std::invalid_argument("v must have one entry per grid node");
            std::vector<double> in(v.data(), v.data() + v.size()), out, mag;
            {
              py::gil_scoped_release release;
              b.solver->apply(in, out, mag);
            }
            return py::make_tuple(as_grid_array(b.grid, out), as_grid_array(b.grid, mag));
          },
          py::arg("v"),
          "(out, magnitude): the operator's row sums sum_j w_ij (v_i - v_j) at every free node (0 at Dirichlet "
          "nodes) and sum_j w_ij (|v_i| + |v_j|), whose 16 eps bounds the rounding of out.")
      .def(
          "certify",
          [](BoundMultigrid& b, py::array_t<double, py::array::c_style | py::array::forcecast> values,
             py::array_t<double, py::array::c_style | py::array::forcecast> x, double tolerance,
             double accuracy) -> py::object {
            if (values.size() != b.grid.size() || x.size() != b.grid.size())
              throw std::invalid_argument("values and x must have one entry per grid node");
            std::vector<double> v(values.data(), values.data() + values.size()), xs(x.data(), x.data() + x.size());
            Certificate cert;
            bool ok = false;
            std::vector<std::uint8_t> resolved;
            {
              py::gil_scoped_release release;
              ok = certify(*b.solver, v, xs, tolerance, cert);
              if (ok) resolved = certified_nodes(*b.solver, xs, cert.bound, accuracy);
            }
            py::dict out;
            out["iterations"] = cert.iterations;
            out["repaired"] = cert.repaired;
            out["scale"] = cert.scale;
            out["bound"] = ok ? py::object(as_grid_array(b.grid, cert.bound)) : py::none();
            if (ok) {
              std::vector<double> flags(resolved.begin(), resolved.end());
              out["resolved"] = as_grid_array(b.grid, flags).attr("astype")("bool");
            } else {
              out["resolved"] = py::none();
            }
            return out;
          },
          py::arg("values"), py::arg("x"), py::arg("tolerance") = 1e-2, py::arg("accuracy") = 1e-3,
          "The certificate of docs/planner.md for a solution x of this operator with the Dirichlet nodes at "
          "`values`: {bound (|W - x| <= bound at every node, W the exact solution; None when no certificate was "
          "found), resolved (the free nodes with a usable certified direction), iterations, scale, repaired}.")
      .def_property_readonly(
          "converged", [](const BoundMultigrid& b) { return b.report.converged; },
          "whether the last solve reached its tolerance")
      .def_property_readonly(
          "iterations", [](const BoundMultigrid& b) { return b.report.iterations; }, "CG iterations of the last solve")
      .def_property_readonly(
          "relative_residual", [](const BoundMultigrid& b) { return b.report.relative_residual; },
          "||b - A x|| / ||b|| at the end of the last solve")
      .def_property_readonly("ranks", [](const BoundMultigrid& b) { return b.solver->ranks(); });
}
}  // namespace

void bind_planner(py::module_& m) {
  bind_settings(m);
  bind_field(m);
  bind_plan_result(m);
  bind_plan_functions(m);
  bind_multigrid(m);
}

}  // namespace hpfvva_py
