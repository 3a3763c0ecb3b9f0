#include "hpfvva/planner/planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <sstream>

#include "hpfvva/errors.hpp"
#include "hpfvva/planner/multigrid.hpp"
#include "hpfvva/planner/potential.hpp"
#include "hpfvva/planner/problem.hpp"

namespace hpfvva {

const char* to_string(ProblemType t) {
  switch (t) {
    case ProblemType::harmonic:
      return "harmonic";
    case ProblemType::directional:
      return "directional";
    case ProblemType::weighted:
      return "weighted";
    case ProblemType::drift:
      return "drift";
  }
  return "harmonic";
}
const char* to_string(Formulation f) { return f == Formulation::scaled ? "scaled" : "direct"; }
const char* to_string(PlanStatus s) { return s == PlanStatus::reached ? "reached" : "not_reached"; }
const char* to_string(DirectionalStatus s) {
  switch (s) {
    case DirectionalStatus::none:
      return "none";
    case DirectionalStatus::settled:
      return "settled";
    case DirectionalStatus::cycle:
      return "cycle";
    case DirectionalStatus::not_settled:
      return "not_settled";
  }
  return "none";
}

const char* to_string(SolverMethod m) {
  switch (m) {
    case SolverMethod::automatic:
      return "auto";
    case SolverMethod::direct:
      return "direct";
    case SolverMethod::multigrid:
      return "multigrid";
  }
  return "?";
}

bool chooses_multigrid(SolverMethod method, Formulation formulation, int dims, std::int64_t unknowns, bool sensed) {
  if (formulation != Formulation::scaled) return false;  // eq. (1) as printed: always the direct solve
  const std::int64_t threshold = dims == 3 ? kMultigridUnknowns3d : kMultigridUnknowns2d;
  return method == SolverMethod::multigrid || (method == SolverMethod::automatic && (sensed || unknowns > threshold));
}

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double distance(const Vec3& a, const Vec3& b, int dims) {
  double s = 0.0;
  for (int k = 0; k < dims; ++k) s += (a[k] - b[k]) * (a[k] - b[k]);
  return std::sqrt(s);
}

// Nodes of the grid cell holding p.
std::vector<std::int64_t> cell_corners(const Grid& g, const Vec3& p) {
  std::int64_t i0[3] = {0, 0, 0};
  for (int k = 0; k < g.dims; ++k) {
    const auto i = static_cast<std::int64_t>(std::floor((p[k] - g.lower[k]) / g.spacing));
    i0[k] = std::clamp<std::int64_t>(i, 0, g.shape[k] - 2);
  }
  std::vector<std::int64_t> out;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int c = 0; c < (g.dims == 3 ? 2 : 1); ++c) out.push_back(g.index(i0[0] + a, i0[1] + b, i0[2] + c));
  return out;
}

void check_endpoints(const PlannerSettings& st) {
  const Grid& g = st.grid;
  if (!g.contains(st.goal)) throw SettingError("goal", "goal lies outside the world");
  if (!g.contains(st.start)) throw SettingError("start", "start lies outside the world");
  if (!st.obstacles.empty() && signed_distance(st.obstacles, st.goal) <= 0.0)
    throw SettingError("goal", "goal lies inside an obstacle");
  if (!st.obstacles.empty() && signed_distance(st.obstacles, st.start) <= 0.0)
    throw SettingError("start", "start lies inside an obstacle");
}

// The ranks a plan's classification is split over: those its multigrid solve will be split over (every rank of
// a world of several calls plan() then, as that solve needs), else one. A plan that may take the direct solve
// (`auto` below its threshold of unknowns, eq. (1) as printed) classifies the whole grid on each rank, as before.
Slabs classification_slabs(const PlannerSettings& st) {
  const Grid& g = st.grid;
  if (st.formulation != Formulation::scaled) return Slabs::of(g.shape[0], MpiWorld{});
  const std::int64_t threshold = g.dims == 3 ? kMultigridUnknowns3d : kMultigridUnknowns2d;
  const bool possible = st.method == SolverMethod::multigrid ||
                        (st.method == SolverMethod::automatic && (st.sensed || g.size() > threshold));
  return possible ? Slabs::running(g.shape[0]) : Slabs::of(g.shape[0], MpiWorld{});
}

// Stage 1, node classification: obstacles (inflated by the margin), the problem's own kinds, the goal region,
// the goal's connected component (breadth-first over the stencil's neighbours; the rest is cut off) and
// whether the start belongs to it.
std::vector<std::uint8_t> classify_nodes(const PlannerSettings& st, const Problem& problem, PlanResult& res) {
  const Grid& g = st.grid;
  const std::int64_t n = g.size();
  // The obstacles: each rank marks its own slab (MultigridSolver's split), then all of them are gathered.
  const Slabs slabs = classification_slabs(st);
  std::vector<std::uint8_t> kind = mark_nodes(g, st.obstacles, res.margin, slabs.lo[slabs.rank], slabs.hi[slabs.rank]);
  gather_slabs(kind, slabs, g.shape[1] * g.shape[2]);
  res.solver.classification_ranks = slabs.size;
  problem.mark(kind);
  res.nodes.cells = n;
  for (std::int64_t i = 0; i < n; ++i) res.nodes.free_cells += (kind[i] == kFree);

  // The goal: the free nodes within its radius (the rim included), searched in its bounding box only.
  std::deque<std::int64_t> queue;
  std::int64_t lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  const double reach = res.goal_radius + g.tie();
  for (int k = 0; k < g.dims; ++k) {  // clamped as doubles first: no cast of a value beyond the grid's range
    const double top = static_cast<double>(g.shape[k] - 1);
    lo[k] =
        static_cast<std::int64_t>(std::clamp(std::floor((st.goal[k] - reach - g.lower[k]) / g.spacing) - 1, 0.0, top));
    hi[k] =
        static_cast<std::int64_t>(std::clamp(std::ceil((st.goal[k] + reach - g.lower[k]) / g.spacing) + 1, 0.0, top));
  }
  for (std::int64_t i0 = lo[0]; i0 <= hi[0]; ++i0)
    for (std::int64_t i1 = lo[1]; i1 <= hi[1]; ++i1)
      for (std::int64_t i2 = lo[2]; i2 <= hi[2]; ++i2) {
        const std::int64_t i = g.index(i0, i1, i2);
        if (kind[i] == kFree && distance(g.node(i), st.goal, g.dims) <= reach) {  // rim: goal
          kind[i] = kGoal;
          queue.push_back(i);
        }
      }
  res.nodes.goal_cells = static_cast<std::int64_t>(queue.size());
  if (queue.empty()) {
    std::ostringstream msg;
    msg << "the goal region (radius " << res.goal_radius
        << ") holds no free grid node; increase goal_radius or refine the resolution";
    throw SettingError("goal_radius", msg.str());
  }
  const std::vector<std::uint8_t> seen = goal_component(g, kind);
  for (std::int64_t i = 0; i < n; ++i) {
    if (kind[i] == kFree && !seen[i]) kind[i] = kUnreached;
    res.nodes.reachable_cells += (kind[i] == kFree || kind[i] == kGoal);
  }

  bool corner_connected = false, any_open_corner = false;
  for (auto c : cell_corners(g, st.start)) {
    if (kind[c] == kFree || kind[c] == kGoal) corner_connected = true;
    if (kind[c] != kObstacle) any_open_corner = true;
  }
  res.start_connected = problem.start_connected(kind, corner_connected);
  if (!any_open_corner) {
    std::ostringstream msg;
    msg << "start lies within the obstacle margin (" << res.margin
        << ") at this resolution: every node of its grid cell is an obstacle node; refine the resolution or move the "
           "start";
    throw SettingError("start", msg.str());
  }
  return kind;
}

// Stage 5, the kinematic path of eq. (2) from the start (or the report that there is none).
void trace_path(const PlannerSettings& st, const Problem& problem, PlanResult& res) {
  if (!res.start_connected) {
    res.status = PlanStatus::not_reached;
    res.message = "the start is not connected to the goal: no free route exists at this resolution";
    res.path.points.push_back(st.start);
    res.path.s.push_back(0.0);
    res.path.status = PathStatus::unreachable;
    res.path.min_clearance =
        st.obstacles.empty() ? std::numeric_limits<double>::infinity() : signed_distance(st.obstacles, st.start);
    res.path.min_boundary_clearance = std::numeric_limits<double>::infinity();
    return;
  }
  if (!st.compute_path) return;
  const auto t_path = Clock::now();
  res.path = integrate_path(*res.field, problem.avoided(), st.start, st.goal, res.goal_radius, st.path);
  res.timings.path = seconds_since(t_path);
  res.status = res.path.status == PathStatus::reached ? PlanStatus::reached : PlanStatus::not_reached;
  res.message = res.path.message;
}
}  // namespace

KinematicPath path_from(const PlannerSettings& st, const PlanResult& planned, const Vec3& start) {
  if (!planned.field) throw std::invalid_argument("path_from: the plan has no field");
  if (st.fitness.size() || planned.problem == ProblemType::weighted)
    throw std::invalid_argument("path_from: an eq. (4) field depends on its start (V = 1 there): plan again");
  PlannerSettings moved = st;
  moved.start = start;
  const std::unique_ptr<Problem> problem = make_problem(moved);
  const std::vector<std::uint8_t>& kind = planned.field->kind();
  bool corner_connected = false;
  for (auto c : cell_corners(st.grid, start))
    corner_connected = corner_connected || kind[c] == kFree || kind[c] == kGoal;
  if (!problem->start_connected(kind, corner_connected)) {
    KinematicPath out;
    out.points.push_back(start);
    out.s.push_back(0.0);
    out.status = PathStatus::unreachable;
    out.message = "the start is not connected to the goal: no free route exists at this resolution";
    out.min_clearance =
        st.obstacles.empty() ? std::numeric_limits<double>::infinity() : signed_distance(st.obstacles, start);
    out.min_boundary_clearance = std::numeric_limits<double>::infinity();
    return out;
  }
  return integrate_path(*planned.field, problem->avoided(), start, st.goal, planned.goal_radius, st.path);
}

double default_margin(const Grid& grid) { return 0.5 * grid.spacing * std::sqrt(static_cast<double>(grid.dims)); }

PlanResult plan(const PlannerSettings& st) {
  const Grid& g = st.grid;
  PlanResult res;
  res.margin = st.margin < 0.0 ? default_margin(g) : st.margin;
  res.goal_radius = st.goal_radius > 0.0 ? st.goal_radius : 2.0 * g.spacing;
  check_endpoints(st);
  const std::unique_ptr<Problem> problem = make_problem(st);
  res.problem = problem->type();
  res.start_radius = problem->start_radius();

  const auto t_classify = Clock::now();
  const std::vector<std::uint8_t> kind = classify_nodes(st, *problem, res);  // stage 1
  std::vector<double> cond = problem->conductivity(kind, res);               // stage 2
  const double classify_seconds = seconds_since(t_classify);
  std::vector<XFloat> w = solve_potential(st, *problem, kind, cond, res);  // stage 3 (potential.cpp)
  res.timings.assemble += classify_seconds;
  res.timings.solve = res.timings.assemble + res.timings.factor + res.timings.triangular;

  problem->finish(kind, w);  // stage 4
  auto field = std::make_shared<HarmonicField>(g, std::move(w), kind, problem->zero_flux());
  problem->configure(*field);
  if (!cond.empty()) field->set_conductivity(cond);  // eq. (3), (4): the direction of the discrete flux
  res.nodes.flat_cells = field->count_flat(st.flat_tolerance, st.formulation == Formulation::scaled);
  res.field = field;

  trace_path(st, *problem, res);  // stage 5
  return res;
}

}  // namespace hpfvva
