#include "hpfvva/planner/replanner.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <string>

#include "hpfvva/planner/potential.hpp"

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
  potential_ = std::make_unique<PotentialResolver>(st, method_, kind_, *base_.field);
}

Replanner::~Replanner() = default;

std::int64_t Replanner::last_flat_cells() const { return last_ ? last_->count_flat(st_.flat_tolerance, true) : 0; }

int Replanner::ranks() const { return potential_->ranks(); }

int Replanner::analyses() const { return potential_->analyses(); }

int Replanner::iterations() const { return potential_->iterations(); }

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
  std::vector<XFloat> w = potential_->solve(kind, moving);  // potential.cpp
  auto field = std::make_shared<HarmonicField>(g, std::move(w), std::move(kind), st_.open_boundary);
  last_ = field;  // its flat cells are counted when asked for (not on every replan)
  ++replans_;
  seconds_ += seconds_since(t0);
  return field;
}

}  // namespace hpfvva
