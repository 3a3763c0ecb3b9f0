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

// How deep remainders are solved: after a direct solve (multigrid_tolerance 0), by the direct extended-range
// solve, below 1e-200; after a multigrid solve, below safety x tolerance, by multigrid (on the remainder's
// bounding box) while more than direct_limit_for() unknowns remain and by the direct solve after that.
struct DeepSolve {
  double multigrid_tolerance = 0.0;
  double safety = 1e3;
  std::int64_t direct_limit = 200000;
  int max_iterations = 500;
  bool cost_model_3d = false;  // 3-D: direct_limit_for() weighs the direct factor against multigrid levels
  // After a multigrid solve on this grid. 2-D: the direct solve takes every remainder whose factor fits (up to
  // 2,000,000 unknowns, ~2 GB), since it gains 200 orders of magnitude a level against multigrid's ~7 (a deep
  // 2-D maze would need hundreds of multigrid levels), and a 2-D factor costs little more than its size. 3-D:
  // a nested-dissection factor costs ~ unknowns^2, a multigrid level ~ the box's nodes: see direct_limit_for().
  static DeepSolve after_multigrid(const Grid& grid, double tolerance, int max_iterations) {
    DeepSolve how;
    how.multigrid_tolerance = tolerance;
    how.max_iterations = max_iterations;
    how.direct_limit = grid.dims == 2 ? 2000000 : 200000;
    how.cost_model_3d = grid.dims == 3;
    return how;
  }
  // The largest remainder the direct solve takes, for a remainder whose bounding box has box_nodes nodes. 3-D:
  // where the factor's cost, c_d count^2, matches four multigrid levels on the box, 4 c_m box_nodes; measured on
  // the 65^3 city of bench/sensing.py, c_d = 7.8e-10 s (64,000 unknowns: 3.2 s) and c_m = 1.8e-6 s a node
  // (a set-up and 13 CG iterations), so count = sqrt(9,200 box_nodes): 50,000 unknowns on a 65^3 box.
  std::int64_t direct_limit_for(int dims, std::int64_t box_nodes) const {
    if (dims != 3 || !cost_model_3d) return direct_limit;
    const double balance = std::sqrt(1e4 * static_cast<double>(box_nodes));
    return std::min<std::int64_t>(direct_limit, static_cast<std::int64_t>(balance));
  }
};

// Deep mazes: nodes whose W the solve could not resolve (below the floor of `how`, or 0) solved again as their
// own Dirichlet problems, rescaled, until every connected free node is resolved.
void resolve_deep_regions(const Grid& g, const std::vector<std::uint8_t>& kind, bool open, std::vector<XFloat>& w,
                          PlanResult& res, const std::vector<double>& conductivity, const DeepSolve& how = {});

}  // namespace hpfvva
