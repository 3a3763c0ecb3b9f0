// The boundary-value problems of section II as three problem types over one grid. Each says what it adds to
// the node classification, which conductivity it solves with, what follows the first solve, and what the
// solved field needs before it is sampled:
//   eq. (1)  harmonic:    lap V = 0, V = 1 on obstacles (and the outer boundary unless open), V = 0 at the goal.
//   eq. (3)  directional: div(sigma grad V) = 0 with sigma = sigma_f / sigma_b by the sign of -grad V . Lambda
//                         in the regions Omega' (a fixed-point iteration: sigma depends on V).
//   eq. (4)  weighted:    div(beta grad V) = 0, V = 1 on the start region, V = 0 at the goal, zero flux outside;
//                         beta = 0 nodes leave the problem.
#pragma once
#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <vector>

#include "hpfvva/planner/planner.hpp"

namespace hpfvva {

class Problem {
 public:
  explicit Problem(const PlannerSettings& settings) : st_(settings) {}
  virtual ~Problem() = default;
  virtual ProblemType type() const = 0;
  // Zero flux across the outer boundary (eq. (4) always; eq. (1) and (3) with an open boundary).
  virtual bool zero_flux() const { return st_.open_boundary; }
  // Node kinds the problem adds once obstacles are marked (before the goal region and connectivity).
  virtual void mark(std::vector<std::uint8_t>& kind) const = 0;
  // Whether the start reaches the goal's component, given the connectivity of every node.
  virtual bool start_connected(const std::vector<std::uint8_t>& kind, bool corner_connected) const {
    (void)kind;
    return corner_connected;
  }
  // Conductivity per node for the first solve (empty: 1 everywhere, the plain Laplacian).
  virtual std::vector<double> conductivity(const std::vector<std::uint8_t>& kind, PlanResult& res) const = 0;
  // The solve again with new conductivities on the same nodes, its deep remainders resolved; `previous`: the
  // last solution (a multigrid solve starts from it).
  using Resolve =
      std::function<std::vector<XFloat>(const std::vector<double>& conductivity, const std::vector<XFloat>& previous)>;
  // After the first solve: eq. (3)'s iteration on sigma; nothing for the linear problems.
  virtual void iterate(std::vector<double>& conductivity, const Resolve& resolve, std::vector<XFloat>& w,
                       PlanResult& res) const {
    (void)conductivity, (void)resolve, (void)w, (void)res;
  }
  // Before the field is sampled: values for nodes outside the problem, and the field's own set-up.
  virtual void finish(const std::vector<std::uint8_t>& kind, std::vector<XFloat>& w) const { (void)kind, (void)w; }
  virtual void configure(HarmonicField& field) const { (void)field; }
  // Eq. (4)'s start region radius as used (0: no start region).
  virtual double start_radius() const { return 0.0; }
  // Shapes the kinematic path must never enter (obstacles, and eq. (4)'s beta = 0 regions).
  ShapeList avoided() const;

 protected:
  const PlannerSettings& st_;
};

std::unique_ptr<Problem> make_problem(const PlannerSettings& settings);

}  // namespace hpfvva
