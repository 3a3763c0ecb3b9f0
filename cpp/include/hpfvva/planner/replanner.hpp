// Replanning eq. (1) around moving spheres (other vehicles), and around the obstacles a sensing vehicle has seen,
// on a fixed world. The unknowns are every free node
// connected to the goal in the static world; a node inside a moving sphere (grown by the margin) becomes
// Dirichlet W = 0.
//   direct:    its row and column of the matrix turn into the identity, which changes values only, so each replan
//              is one numeric refactorization on the one symbolic analysis and two triangular solves;
//   multigrid: the HYPRE grid, matrix and vectors are kept; a replan sets only the rows the spheres changed,
//              builds the hierarchy again and runs CG from the previous replan's solution (a warm start), its
//              deep remainders re-solved as in plan().
// The method follows the settings as plan() chooses it (auto: multigrid for large 3-D grids).
#pragma once
#include <memory>
#include <vector>

#include "hpfvva/planner/planner.hpp"

namespace hpfvva {

class PotentialResolver;

class Replanner {
 public:
  explicit Replanner(const PlannerSettings& settings);  // harmonic (eq. 1) settings: grid, obstacles, goal
  ~Replanner();
  // blocked (empty, or one flag per node): further nodes that are obstacles now (a sensing vehicle's seen
  // obstacles, and unseen nodes when unknown space is an obstacle); a node the static world has free.
  std::shared_ptr<const HarmonicField> replan(const std::vector<Vec3>& centers, const std::vector<double>& radii,
                                              const std::vector<std::uint8_t>& blocked = {});
  int replans() const { return replans_; }
  int analyses() const;                        // symbolic analyses of the direct factor (0 with multigrid)
  int ranks() const;                           // MPI ranks the replans are split over (1: direct, one process)
  std::int64_t last_flat_cells() const;        // of the last replan's field
  double seconds() const { return seconds_; }  // over every replan
  double goal_radius() const { return goal_radius_; }
  SolverMethod method() const { return method_; }
  int iterations() const;                                   // multigrid: CG iterations over every replan
  const PlanResult& initial_plan() const { return base_; }  // the static world's plan (timings: a cold solve)

 private:
  PlannerSettings st_;
  PlanResult base_;
  std::vector<std::uint8_t> kind_;
  SolverMethod method_ = SolverMethod::direct;
  std::unique_ptr<PotentialResolver> potential_;  // the solves (potential.hpp), on the static world's operator
  int replans_ = 0;
  std::shared_ptr<const HarmonicField> last_;
  double seconds_ = 0.0;
  double margin_ = 0.0;
  double goal_radius_ = 0.0;
};

}  // namespace hpfvva
