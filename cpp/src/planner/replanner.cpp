#include "hpfvva/planner/replanner.hpp"

#include <algorithm>
#include <chrono>

namespace hpfvva {
namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
}  // namespace

Replanner::Replanner(const PlannerSettings& st) : st_(st) {
  PlannerSettings probe = st;
  probe.compute_path = false;
  const PlanResult base = plan(probe);  // validates the world and marks the static nodes
  kind_ = base.field->kind();
  margin_ = base.margin;
  goal_radius_ = base.goal_radius;
  const Grid& g = st.grid;
  std::vector<std::uint8_t> dirichlet(g.size());
  for (std::int64_t i = 0; i < g.size(); ++i) dirichlet[i] = kind_[i] != kFree;
  solver_ = std::make_unique<HarmonicSolver>(LaplacianSystem::assemble(g, dirichlet, st.open_boundary));
  std::vector<double> values(g.size());
  for (std::int64_t i = 0; i < g.size(); ++i) values[i] = kind_[i] == kGoal ? 1.0 : 0.0;
  base_rhs_ = solver_->system().rhs(values);
}

std::shared_ptr<const HarmonicField> Replanner::replan(const std::vector<Vec3>& centers,
                                                       const std::vector<double>& radii) {
  const auto t0 = Clock::now();
  const Grid& g = st_.grid;
  const LaplacianSystem& sys = solver_->system();
  std::vector<std::uint8_t> moving(sys.matrix.n, 0);
  std::vector<std::uint8_t> kind = kind_;
  // A vehicle's goal is never covered by another's sphere (the other may sit on it at the start, as in the
  // antipodal test): the nodes within the goal radius plus two cells of it stay free, so the field keeps
  // leading to the goal and the vehicle meets the other there only if it is still there.
  const double keep = goal_radius_ + 2.0 * g.spacing;
  auto near_goal = [&](std::int64_t i) {
    const Vec3 x = g.node(i);
    double d2 = 0.0;
    for (int k = 0; k < g.dims; ++k) d2 += (x[k] - st_.goal[k]) * (x[k] - st_.goal[k]);
    return d2 <= keep * keep;
  };
  for (std::size_t c = 0; c < centers.size(); ++c) {
    ShapeList one{std::make_shared<SphereShape>(g.dims, centers[c], std::max(radii[c], 1e-12))};
    const auto mask = mark_nodes(g, one, margin_);
    for (std::int64_t i = 0; i < g.size(); ++i)
      if (mask[i] && sys.unknown_of_node[i] >= 0 && !near_goal(i)) {
        moving[sys.unknown_of_node[i]] = 1;
        kind[i] = kObstacle;
      }
  }
  std::vector<double> values = sys.matrix.values;
  for (std::int64_t j = 0; j < sys.matrix.n; ++j)
    for (std::int64_t k = sys.matrix.colptr[j]; k < sys.matrix.colptr[j + 1]; ++k) {
      const std::int64_t i = sys.matrix.rowind[k];
      if (i == j) {
        if (moving[j]) values[k] = 1.0;
      } else if (moving[i] || moving[j]) {
        values[k] = 0.0;
      }
    }
  solver_->factor().refactor(values);
  std::vector<double> b = base_rhs_;
  for (std::int64_t u = 0; u < sys.matrix.n; ++u)
    if (moving[u]) b[u] = 0.0;
  const std::vector<XFloat> x = solver_->factor().solve_extended(b);
  std::vector<XFloat> w(g.size());
  for (std::int64_t i = 0; i < g.size(); ++i) w[i] = XFloat::from_double(kind_[i] == kGoal ? 1.0 : 0.0);
  for (std::int64_t u = 0; u < sys.matrix.n; ++u)
    if (!moving[u]) w[sys.node_of_unknown[u]] = x[u];
  auto field = std::make_shared<HarmonicField>(g, std::move(w), std::move(kind), st_.open_boundary);
  last_flat_ = field->count_flat(st_.flat_tolerance, true);
  ++replans_;
  seconds_ += seconds_since(t0);
  return field;
}

}  // namespace hpfvva
