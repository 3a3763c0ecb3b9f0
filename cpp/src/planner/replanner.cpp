#include "hpfvva/planner/replanner.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <string>

#include "hpfvva/planner/multigrid.hpp"
#include "hpfvva/planner/problem.hpp"

namespace hpfvva {
namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
}  // namespace

Replanner::Replanner(const PlannerSettings& st) : st_(st) {
  PlannerSettings probe = st;
  probe.compute_path = false;
  base_ = plan(probe);  // validates the world and marks the static nodes
  kind_ = base_.field->kind();
  margin_ = base_.margin;
  goal_radius_ = base_.goal_radius;
  method_ = base_.solver.method;
  const Grid& g = st.grid;
  std::vector<std::uint8_t> dirichlet(g.size());
  for (std::int64_t i = 0; i < g.size(); ++i) dirichlet[i] = kind_[i] != kFree;
  if (method_ == SolverMethod::multigrid) {
    multigrid_ = std::make_unique<MultigridSolver>(g, st.tolerance, st.max_iterations);
    multigrid_->set_operator(dirichlet, st.open_boundary, {});  // the static world's operator: replans change rows
    operator_ = dirichlet;
    previous_.resize(g.size());
    for (std::int64_t i = 0; i < g.size(); ++i) previous_[i] = base_.field->attraction()[i].to_double();
    return;
  }
  solver_ = std::make_unique<HarmonicSolver>(LaplacianSystem::assemble(g, dirichlet, st.open_boundary));
  std::vector<double> values(g.size());
  for (std::int64_t i = 0; i < g.size(); ++i) values[i] = kind_[i] == kGoal ? 1.0 : 0.0;
  base_rhs_ = solver_->system().rhs(values);
}

Replanner::~Replanner() = default;

std::int64_t Replanner::last_flat_cells() const { return last_ ? last_->count_flat(st_.flat_tolerance, true) : 0; }

int Replanner::ranks() const { return multigrid_ ? multigrid_->ranks() : 1; }

int Replanner::analyses() const { return solver_ ? solver_->factor().analyze_count() : 0; }

std::shared_ptr<const HarmonicField> Replanner::replan(const std::vector<Vec3>& centers,
                                                       const std::vector<double>& radii,
                                                       const std::vector<std::uint8_t>& blocked) {
  const auto t0 = Clock::now();
  const Grid& g = st_.grid;
  const std::int64_t n = g.size();
  if (!blocked.empty() && static_cast<std::int64_t>(blocked.size()) != n)
    throw std::invalid_argument("Replanner::replan: one blocked flag per node expected");
  if (centers.size() != radii.size()) throw std::invalid_argument("Replanner::replan: one radius per centre expected");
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
  std::vector<std::uint8_t> moving(n, 0);  // by node
  for (std::size_t c = 0; c < centers.size(); ++c) {
    ShapeList one{std::make_shared<SphereShape>(g.dims, centers[c], std::max(radii[c], 1e-12))};
    const auto mask = mark_nodes(g, one, margin_);
    for (std::int64_t i = 0; i < n; ++i)
      if (mask[i] && kind_[i] == kFree && !near_goal(i)) {
        moving[i] = 1;
        kind[i] = kObstacle;
      }
  }
  if (!blocked.empty())
    for (std::int64_t i = 0; i < n; ++i)
      if (blocked[i] && kind_[i] == kFree) {
        moving[i] = 1;
        kind[i] = kObstacle;
      }
  // Free nodes the new obstacles cut off from the goal hold W = 0 exactly, as plan() has them (kUnreached): an
  // iterative solve would leave its residual there, a false direction where there is none.
  const std::vector<std::uint8_t> connected = goal_component(g, kind);
  for (std::int64_t i = 0; i < n; ++i)
    if (kind[i] == kFree && !connected[i]) {
      kind[i] = kUnreached;
      moving[i] = 1;  // Dirichlet W = 0
    }
  std::vector<XFloat> w(n);
  for (std::int64_t i = 0; i < n; ++i) w[i] = XFloat::from_double(kind_[i] == kGoal ? 1.0 : 0.0);
  if (multigrid_) {
    std::vector<std::uint8_t> dirichlet(n);
    std::vector<double> values(n, 0.0);
    for (std::int64_t i = 0; i < n; ++i) {
      dirichlet[i] = kind[i] != kFree;
      if (kind[i] == kGoal) values[i] = 1.0;
      if (dirichlet[i]) previous_[i] = values[i];
    }
    // Only the rows that changed since the last operator (the spheres' old and new nodes, and their neighbours).
    Index3 lo{g.shape[0], g.shape[1], g.shape[2]}, hi{-1, -1, -1};
    for (std::int64_t i = 0; i < n; ++i)
      if (dirichlet[i] != operator_[i]) {
        const Index3 a = g.unravel(i);
        for (int k = 0; k < 3; ++k) {
          lo[k] = std::min(lo[k], a[k] - 1);
          hi[k] = std::max(hi[k], a[k] + 1);
        }
      }
    // A new hierarchy for the new operator: a set-up costs less than the CG iterations a stale one adds (on the
    // replan sweep of bench/multigrid_scale.py at 65^3: 9.8 iterations a replan with it, 12.8 without).
    multigrid_->update_rows(dirichlet, lo, hi, true);
    operator_ = std::move(dirichlet);
    MultigridReport report;
    std::vector<double> v = multigrid_->solve(values, report, previous_);
    iterations_ += report.iterations;
    for (std::int64_t i = 0; i < n; ++i)
      if (kind[i] == kFree) w[i] = XFloat::from_double(std::max(v[i], 0.0));
    previous_ = std::move(v);
    PlanResult scratch;
    const DeepSolve how = DeepSolve::after_multigrid(g, st_.tolerance, st_.max_iterations);
    resolve_deep_regions(g, kind, st_.open_boundary, w, scratch, {}, how);
    iterations_ += scratch.solver.iterations;
  } else {
    const LaplacianSystem& sys = solver_->system();
    std::vector<double> values = sys.matrix.values;
    for (std::int64_t j = 0; j < sys.matrix.n; ++j) {
      const bool mj = moving[sys.node_of_unknown[j]];
      for (std::int64_t k = sys.matrix.colptr[j]; k < sys.matrix.colptr[j + 1]; ++k) {
        const std::int64_t i = sys.matrix.rowind[k];
        if (i == j) {
          if (mj) values[k] = 1.0;
        } else if (mj || moving[sys.node_of_unknown[i]]) {
          values[k] = 0.0;
        }
      }
    }
    solver_->factor().refactor(values);
    std::vector<double> b = base_rhs_;
    for (std::int64_t u = 0; u < sys.matrix.n; ++u)
      if (moving[sys.node_of_unknown[u]]) b[u] = 0.0;
    // CHOLMOD's own triangular solves in double precision: L is an M-matrix and b >= 0, so every term of the
    // substitutions has one sign and W keeps its relative accuracy down to the underflow; what falls below
    // plan()'s level-0 floor (1e-200; a maze of seen walls can be deep) is re-solved as plan() does.
    const std::vector<double> x = solver_->factor().solve(b);
    for (std::int64_t u = 0; u < sys.matrix.n; ++u)
      if (!moving[sys.node_of_unknown[u]]) w[sys.node_of_unknown[u]] = XFloat::from_double(std::max(x[u], 0.0));
    PlanResult scratch;
    resolve_deep_regions(g, kind, st_.open_boundary, w, scratch, {});
  }
  auto field = std::make_shared<HarmonicField>(g, std::move(w), std::move(kind), st_.open_boundary);
  last_ = field;  // its flat cells are counted when asked for (not on every replan)
  ++replans_;
  seconds_ += seconds_since(t0);
  return field;
}

}  // namespace hpfvva
