// Replanning eq. (1) around moving spheres (other vehicles) on a fixed world, re-using the factorization's
// symbolic analysis: the unknowns are every free node connected to the goal; a node inside a moving sphere
// (grown by the margin) becomes Dirichlet W = 0 by turning its row and column of the matrix into the identity,
// which changes values only, so each replan is one numeric refactorization and two triangular solves.
#pragma once
#include <memory>
#include <vector>

#include "hpfvva/planner/planner.hpp"

namespace hpfvva {

class Replanner {
 public:
  explicit Replanner(const PlannerSettings& settings);  // harmonic (eq. 1) settings: grid, obstacles, goal
  std::shared_ptr<const HarmonicField> replan(const std::vector<Vec3>& centers, const std::vector<double>& radii);
  int replans() const { return replans_; }
  int analyses() const { return solver_->factor().analyze_count(); }
  std::int64_t last_flat_cells() const { return last_flat_; }
  double seconds() const { return seconds_; }
  double goal_radius() const { return goal_radius_; }

 private:
  PlannerSettings st_;
  std::vector<std::uint8_t> kind_;
  std::unique_ptr<HarmonicSolver> solver_;
  std::vector<double> base_rhs_;
  int replans_ = 0;
  std::int64_t last_flat_ = 0;
  double seconds_ = 0.0;
  double margin_ = 0.0;
  double goal_radius_ = 0.0;
};

}  // namespace hpfvva
