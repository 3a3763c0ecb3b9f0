// The potential of the planners of section II, solved in one place for plan() and for the Replanner: W = 1 - V
// (eq. (1) rewritten, W = 1 on the goal and 0 on the other Dirichlet nodes) in extended-exponent arithmetic by
// the direct sparse Cholesky (CHOLMOD) or by multigrid (HYPRE), as chooses_multigrid() decides, its deep
// remainders re-solved until every connected free node is resolved; or eq. (1) as printed in double precision.
#pragma once
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "hpfvva/planner/harmonic.hpp"
#include "hpfvva/planner/planner.hpp"
#include "hpfvva/planner/problem.hpp"
#include "hpfvva/numerics/xfloat.hpp"

namespace hpfvva {

class MultigridSolver;

// How deep remainders are solved: after a direct solve (multigrid_tolerance 0), by the direct extended-range
// solve, below 1e-200; after a multigrid solve, below safety x tolerance, by multigrid (on the remainder's
// bounding box) while more than direct_limit_for() unknowns remain and by the direct solve after that.
struct DeepSolve {
  double multigrid_tolerance = 0.0;
  double safety = 1e3;
  std::int64_t direct_limit = 200000;
  int max_iterations = 500;
  bool cost_model_3d = false;  // 3-D: direct_limit_for() weighs the direct factor against multigrid levels
  // After a multigrid solve: a node is resolved where certify() bounds its error by `accuracy` times its value
  // and its steepest rise to a neighbour by twice the two bounds (docs/planner.md, "Certified depth"); the
  // certificate's CG solve runs to certificate_tolerance. certify = false: the floor safety x tolerance instead.
  bool certify = false;
  bool certify_always = false;  // also where the floor's remainder is small enough for the direct solve
  double accuracy = 1e-3;
  double certificate_tolerance = 1e-2;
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
    how.certify = true;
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

// Deep mazes: nodes whose W the solve could not resolve (below the floor of `how`, or 0; or, when `deep` is
// given, the free nodes it flags) solved again as their own Dirichlet problems, rescaled, until every connected
// free node is resolved.
void resolve_deep_regions(const Grid& g, const std::vector<std::uint8_t>& kind, bool open, std::vector<XFloat>& w,
                          PlanResult& res, const std::vector<double>& conductivity, const DeepSolve& how = {},
                          const std::vector<std::uint8_t>* deep = nullptr);

// The certificate of docs/planner.md ("Certified depth"). For x, a solution by `solver` of its operator with
// the Dirichlet nodes at `values` (x by node, its Dirichlet entries set to `values` here): bound[i] >= |W_i - x_i|
// at every node, W the exact solution of the discrete problem, from one CG solve on the solver's hierarchy
// (A g = 2 |r|, r the residual of x with its rounding), g made a supersolution node by node where that solve
// left it short, and the discrete maximum principle. False (bound empty) where no certificate was found.
struct Certificate {
  std::vector<double> bound;
  int iterations = 0;   // of the certificate's CG solve
  double scale = 0.0;   // c: bound = c g
  std::int64_t repaired = 0;  // nodes of g raised after the solve
};
bool certify(MultigridSolver& solver, const std::vector<double>& values, std::vector<double>& x, double tolerance,
             Certificate& out);
// The free nodes (flag 1) whose certified value resolves W for a direction: x_i > 0, bound_i <= accuracy x_i, and
// a neighbour j with x_j - x_i >= 2 (bound_i + bound_j) (a true rise: the steepest-ascent direction exists).
std::vector<std::uint8_t> certified_nodes(const MultigridSolver& solver, const std::vector<double>& x,
                                          const std::vector<double>& bound, double accuracy);


// Stage 3 of plan(): the problem's potential on its classified nodes (and its own iteration: eq. (3), drift),
// the solver, its report and timings written into res.
std::vector<XFloat> solve_potential(const PlannerSettings& st, const Problem& problem,
                                    const std::vector<std::uint8_t>& kind, std::vector<double>& conductivity,
                                    PlanResult& res);

// The potential of a field whose Dirichlet nodes change from solve to solve (a Replanner's: other vehicles,
// seen obstacles), on the static world's operator set up once: the direct solve refactors on the one symbolic
// analysis, the multigrid one updates the rows that changed and starts from the last solution. `kind`: the
// static world's node kinds as plan() classified them; `method`: the solver plan() chose for it.
class PotentialResolver {
 public:
  PotentialResolver(const PlannerSettings& settings, SolverMethod method, const std::vector<std::uint8_t>& kind,
                    const HarmonicField& initial);
  ~PotentialResolver();
  // W for the node kinds `kind` (the static ones with `moving` nodes made Dirichlet: obstacles, or cut off).
  std::vector<XFloat> solve(const std::vector<std::uint8_t>& kind, const std::vector<std::uint8_t>& moving);
  int iterations() const { return iterations_; }  // multigrid: CG iterations over every solve
  int ranks() const;
  int analyses() const;  // symbolic analyses of the direct factor (0 with multigrid)

 private:
  const Grid grid_;
  const bool open_;
  const double tolerance_;
  const int max_iterations_;
  const bool certify_, certify_always_;
  const double accuracy_, certificate_tolerance_;
  std::vector<std::uint8_t> static_kind_;
  std::unique_ptr<HarmonicSolver> solver_;
  std::unique_ptr<MultigridSolver> multigrid_;
  std::vector<double> base_rhs_;
  std::vector<std::uint8_t> operator_;  // multigrid: the Dirichlet nodes of the operator as last set
  std::vector<double> previous_;        // multigrid: the last solution (by node), the next solve's first iterate
  int iterations_ = 0;
};

}  // namespace hpfvva
